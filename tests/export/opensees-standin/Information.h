/* stand-in (see README.md): what LuGre.cpp uses of OpenSees's Information */
#ifndef Information_h
#define Information_h
class Information
{
  public:
    Information();
    virtual ~Information();
    virtual int setDouble(double newDouble);
    double theDouble;
};
#endif
