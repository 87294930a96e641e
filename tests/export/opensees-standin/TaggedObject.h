/* stand-in (see README.md), after OpenSees v3.7.1 SRC/tagged/TaggedObject.h */
#ifndef TaggedObject_h
#define TaggedObject_h
#include <OPS_Stream.h>
class TaggedObject
{
  public:
    TaggedObject(int tag);
    virtual ~TaggedObject();
    inline int getTag(void) const { return theTag; }
    virtual void Print(OPS_Stream &s, int flag = 0) = 0;

  protected:
    void setTag(int newTag);

  private:
    int theTag;
};
#endif
