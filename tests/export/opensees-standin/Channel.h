/* stand-in (see README.md): OpenSees's Channel, the vector transfer */
#ifndef Channel_h
#define Channel_h
class Vector;
class ChannelAddress;
class Channel
{
  public:
    Channel();
    virtual ~Channel();
    virtual int sendVector(int dbTag, int commitTag, const Vector &theVector,
                           ChannelAddress *theAddress = 0) = 0;
    virtual int recvVector(int dbTag, int commitTag, Vector &theVector,
                           ChannelAddress *theAddress = 0) = 0;
};
class FEM_ObjectBroker
{
  public:
    FEM_ObjectBroker();
    virtual ~FEM_ObjectBroker();
};
#endif
