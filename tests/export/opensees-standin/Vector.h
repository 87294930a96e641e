/* stand-in (see README.md): what LuGre.cpp uses of OpenSees's Vector */
#ifndef Vector_h
#define Vector_h
class Vector
{
  public:
    Vector(int size);
    ~Vector();
    int Size(void) const { return sz; }
    double operator()(int x) const { return theData[x]; }
    double &operator()(int x) { return theData[x]; }

  private:
    int sz;
    double *theData;
    Vector(const Vector &);
    Vector &operator=(const Vector &);
};
#endif
