/* stand-in (see README.md): OpenSees's Response / MaterialResponse */
#ifndef MaterialResponse_h
#define MaterialResponse_h
#include <Information.h>
class Material;
class Response
{
  public:
    Response(void);
    virtual ~Response();
    virtual int getResponse(void) = 0;
    virtual Information &getInformation(void) { return myInfo; }

  protected:
    Information myInfo;
};
class MaterialResponse : public Response
{
  public:
    MaterialResponse(Material *mat, int id, double val);
    ~MaterialResponse();
    int getResponse(void);

  private:
    Material *theMaterial;
    int responseID;
};
#endif
