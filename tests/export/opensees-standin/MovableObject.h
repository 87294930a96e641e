/* stand-in (see README.md), after OpenSees v3.7.1 SRC/actor/actor/MovableObject.h */
#ifndef MovableObject_h
#define MovableObject_h
class Channel;
class FEM_ObjectBroker;
class Information;
class Parameter;
class MovableObject
{
  public:
    MovableObject(int classTag, int dbTag);
    MovableObject(int classTag);
    virtual ~MovableObject();
    int getClassTag(void) const;
    virtual const char *getClassType(void) const;
    int getDbTag(void) const;
    void setDbTag(int dbTag);
    virtual int sendSelf(int commitTag, Channel &theChannel) = 0;
    virtual int recvSelf(int commitTag, Channel &theChannel, FEM_ObjectBroker &theBroker) = 0;
    virtual int setParameter(const char **argv, int argc, Parameter &param);
    virtual int updateParameter(int parameterID, Information &info);
    virtual int activateParameter(int parameterID);
    virtual int setVariable(const char *variable, Information &);
    virtual int getVariable(const char *variable, Information &);

  private:
    int classTag;
    int dbTag;
};
#endif
