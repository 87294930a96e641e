/* stand-in (see README.md), after OpenSees v3.7.1
 * SRC/material/uniaxial/UniaxialMaterial.h: the same virtual functions in
 * the same order */
#ifndef UniaxialMaterial_h
#define UniaxialMaterial_h
#include <Material.h>
class ID;
class Vector;
class Matrix;
class Information;
class Response;
class SectionForceDeformation;
class UniaxialMaterial : public Material
{
  public:
    UniaxialMaterial(int tag, int classTag);
    UniaxialMaterial();
    virtual ~UniaxialMaterial();
    virtual int setTrialStrain(double strain, double strainRate = 0) = 0;
    virtual int setTrialStrain(double strain, double temperature, double strainRate);
    virtual int setTrial(double strain, double &stress, double &tangent, double strainRate = 0.0);
    virtual int setTrial(double strain, double temperature, double &stress, double &tangent,
                         double &thermalElongation, double strainRate = 0.0);
    virtual double getStrain(void) = 0;
    virtual double getStrainRate(void);
    virtual double getStress(void) = 0;
    virtual double getTangent(void) = 0;
    virtual double getInitialTangent(void) = 0;
    virtual double getDampTangent(void);
    virtual double getRho(void);
    virtual int commitState(void) = 0;
    virtual int revertToLastCommit(void) = 0;
    virtual int revertToStart(void) = 0;
    virtual UniaxialMaterial *getCopy(void) = 0;
    virtual UniaxialMaterial *getCopy(SectionForceDeformation *s);
    virtual Response *setResponse(const char **argv, int argc, OPS_Stream &theOutputStream);
    virtual int getResponse(int responseID, Information &matInformation);
    virtual bool hasFailed(void) { return false; }
    virtual double getStressSensitivity(int gradIndex, bool conditional);
    virtual double getStrainSensitivity(int gradIndex);
    virtual double getTangentSensitivity(int gradIndex);
    virtual double getInitialTangentSensitivity(int gradIndex);
    virtual double getDampTangentSensitivity(int gradIndex);
    virtual double getRhoSensitivity(int gradIndex);
    virtual int commitSensitivity(double strainGradient, int gradIndex, int numGrads);
    virtual double getEnergy(void) { return 0; }
};
#endif
