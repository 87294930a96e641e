/* stand-in (see README.md): the output stream, the operators LuGre.cpp uses */
#ifndef _OPS_Stream
#define _OPS_Stream
#include <MovableObject.h>
class OPS_Stream : public MovableObject
{
  public:
    OPS_Stream(int classTag);
    virtual ~OPS_Stream();
    virtual int tag(const char *);
    virtual int tag(const char *, const char *);
    virtual int endTag();
    virtual int attr(const char *name, int value);
    virtual int attr(const char *name, double value);
    virtual int attr(const char *name, const char *value);
    virtual OPS_Stream &operator<<(char c);
    virtual OPS_Stream &operator<<(const char *s);
    virtual OPS_Stream &operator<<(int n);
    virtual OPS_Stream &operator<<(double n);
    int sendSelf(int commitTag, Channel &theChannel);
    int recvSelf(int commitTag, Channel &theChannel, FEM_ObjectBroker &theBroker);
};
#endif
