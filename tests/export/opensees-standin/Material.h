/* stand-in (see README.md), after OpenSees v3.7.1 SRC/material/Material.h */
#ifndef Material_h
#define Material_h
#include <MovableObject.h>
#include <TaggedObject.h>
class OPS_Stream;
class Information;
class Response;
class Material : public TaggedObject, public MovableObject
{
  public:
    Material(int tag, int classTag);
    virtual ~Material();
    virtual Response *setResponse(const char **argv, int argc, OPS_Stream &s);
    virtual int getResponse(int responseID, Information &info);
    virtual int getResponseSensitivity(int responseID, int gradIndex, Information &info);
    virtual void update(void) { return; }
};
#endif
