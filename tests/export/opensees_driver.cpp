// The OpenSees stand-in's implementation and a zeroLength-like driver (test
// code).  Loads the exported LuGre.so as OpenSees does (dlopen, dlsym
// "OPS_LuGre" after "uniaxialMaterial LuGre ..." has set the input
// arguments), takes the material's getCopy() as a zeroLength element does,
// and steps it through a shipped test with the element's calls: per step
// ops_Dt, Newton iterations setTrialStrain/getTangent/getStress (one
// iterate off the converged displacement), commitState; a revertToLastCommit
// mid-way; sendSelf/recvSelf into a fresh copy that carries on; setResponse
// "z"; Print.  Compares the force with `lugrefit replay` (1e-9 of the peak).
// With --penalty ALPHA the steps are instead the Newton iterations of
// example.tcl's analysis (two nodes held by penalty springs ALPHA).
// usage: opensees_driver LuGre.so DATA.csv REPLAY.csv [--penalty ALPHA] TAG sigma0 ...
//        [-velocity rate]
#include <dlfcn.h>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "Channel.h"
#include "Information.h"
#include "MaterialResponse.h"
#include "UniaxialMaterial.h"
#include "Vector.h"
#include "elementAPI.h"

extern "C" {
#include "drvutil.h"
}

// ---- the stand-in's definitions ------------------------------------------
MovableObject::MovableObject(int ct, int db) : classTag(ct), dbTag(db) {}
MovableObject::MovableObject(int ct) : classTag(ct), dbTag(0) {}
MovableObject::~MovableObject() {}
int MovableObject::getClassTag(void) const { return classTag; }
const char *MovableObject::getClassType(void) const { return "UnknownMovableObject"; }
int MovableObject::getDbTag(void) const { return dbTag; }
void MovableObject::setDbTag(int d) { dbTag = d; }
int MovableObject::setParameter(const char **, int, Parameter &) { return -1; }
int MovableObject::updateParameter(int, Information &) { return -1; }
int MovableObject::activateParameter(int) { return -1; }
int MovableObject::setVariable(const char *, Information &) { return -1; }
int MovableObject::getVariable(const char *, Information &) { return -1; }

struct StderrStream : public OPS_Stream {
    StderrStream() : OPS_Stream(0) {}
};
OPS_Stream::OPS_Stream(int ct) : MovableObject(ct) {}
OPS_Stream::~OPS_Stream() {}
int OPS_Stream::tag(const char *) { return 0; }
int OPS_Stream::tag(const char *, const char *) { return 0; }
int OPS_Stream::endTag() { return 0; }
int OPS_Stream::attr(const char *, int) { return 0; }
int OPS_Stream::attr(const char *, double) { return 0; }
int OPS_Stream::attr(const char *, const char *) { return 0; }
OPS_Stream &OPS_Stream::operator<<(char c) { fputc(c, stderr); return *this; }
OPS_Stream &OPS_Stream::operator<<(const char *s) { fputs(s, stderr); return *this; }
OPS_Stream &OPS_Stream::operator<<(int n) { fprintf(stderr, "%d", n); return *this; }
OPS_Stream &OPS_Stream::operator<<(double n) { fprintf(stderr, "%g", n); return *this; }
int OPS_Stream::sendSelf(int, Channel &) { return 0; }
int OPS_Stream::recvSelf(int, Channel &, FEM_ObjectBroker &) { return 0; }
static StderrStream theErr;
OPS_Stream *opserrPtr = &theErr;
double ops_Dt = 0.0;

TaggedObject::TaggedObject(int t) : theTag(t) {}
TaggedObject::~TaggedObject() {}
void TaggedObject::setTag(int t) { theTag = t; }
Material::Material(int tag, int ct) : TaggedObject(tag), MovableObject(ct) {}
Material::~Material() {}
Response *Material::setResponse(const char **, int, OPS_Stream &) { return 0; }
int Material::getResponse(int, Information &) { return -1; }
int Material::getResponseSensitivity(int, int, Information &) { return -1; }

UniaxialMaterial::UniaxialMaterial(int tag, int ct) : Material(tag, ct) {}
UniaxialMaterial::UniaxialMaterial() : Material(0, 0) {}
UniaxialMaterial::~UniaxialMaterial() {}
int UniaxialMaterial::setTrialStrain(double s, double, double r) { return setTrialStrain(s, r); }
int UniaxialMaterial::setTrial(double s, double &st, double &tg, double r)
{
    int rc = setTrialStrain(s, r);
    st = getStress();
    tg = getTangent();
    return rc;
}
int UniaxialMaterial::setTrial(double s, double, double &st, double &tg, double &el, double r)
{
    el = 0.0;
    return setTrial(s, st, tg, r);
}
double UniaxialMaterial::getStrainRate(void) { return 0.0; }
double UniaxialMaterial::getDampTangent(void) { return 0.0; }
double UniaxialMaterial::getRho(void) { return 0.0; }
UniaxialMaterial *UniaxialMaterial::getCopy(SectionForceDeformation *) { return getCopy(); }
Response *UniaxialMaterial::setResponse(const char **argv, int argc, OPS_Stream &)
{
    if (argc > 0 && strcmp(argv[0], "stress") == 0)
        return new MaterialResponse(this, 1, 0.0);
    return 0;
}
int UniaxialMaterial::getResponse(int id, Information &info)
{
    if (id == 1)
        return info.setDouble(getStress());
    return -1;
}
double UniaxialMaterial::getStressSensitivity(int, bool) { return 0.0; }
double UniaxialMaterial::getStrainSensitivity(int) { return 0.0; }
double UniaxialMaterial::getTangentSensitivity(int) { return 0.0; }
double UniaxialMaterial::getInitialTangentSensitivity(int) { return 0.0; }
double UniaxialMaterial::getDampTangentSensitivity(int) { return 0.0; }
double UniaxialMaterial::getRhoSensitivity(int) { return 0.0; }
int UniaxialMaterial::commitSensitivity(double, int, int) { return 0; }

Vector::Vector(int n) : sz(n), theData(new double[n]()) {}
Vector::~Vector() { delete[] theData; }
Information::Information() : theDouble(0.0) {}
Information::~Information() {}
int Information::setDouble(double d)
{
    theDouble = d;
    return 0;
}
Response::Response(void) {}
Response::~Response() {}
MaterialResponse::MaterialResponse(Material *m, int id, double v) : theMaterial(m), responseID(id)
{
    myInfo.theDouble = v;
}
MaterialResponse::~MaterialResponse() {}
int MaterialResponse::getResponse(void) { return theMaterial->getResponse(responseID, myInfo); }
Channel::Channel() {}
Channel::~Channel() {}
FEM_ObjectBroker::FEM_ObjectBroker() {}
FEM_ObjectBroker::~FEM_ObjectBroker() {}

// a channel that keeps what is sent, by (dbTag, commitTag)
struct MemChannel : public Channel {
    std::map<std::pair<int, int>, std::vector<double> > store;
    int sendVector(int db, int ct, const Vector &v, ChannelAddress *)
    {
        std::vector<double> d(v.Size());
        for (int i = 0; i < v.Size(); i++)
            d[i] = v(i);
        store[std::make_pair(db, ct)] = d;
        return 0;
    }
    int recvVector(int db, int ct, Vector &v, ChannelAddress *)
    {
        std::vector<double> &d = store[std::make_pair(db, ct)];
        if ((int)d.size() != v.Size())
            return -1;
        for (int i = 0; i < v.Size(); i++)
            v(i) = d[i];
        return 0;
    }
};

// the Tcl command's arguments after "uniaxialMaterial LuGre"
static std::vector<std::string> g_args;
static size_t g_next = 0;
extern "C" int OPS_GetNumRemainingInputArgs() { return (int)(g_args.size() - g_next); }
extern "C" int OPS_ResetCurrentInputArg(int c)
{
    g_next = c < 0 ? g_args.size() + c : (size_t)c;
    return 0;
}
extern "C" int OPS_GetIntInput(int *n, int *d)
{
    for (int i = 0; i < *n; i++) {
        char *end;
        if (g_next >= g_args.size())
            return -1;
        d[i] = (int)strtol(g_args[g_next].c_str(), &end, 10);
        if (*end)
            return -1;
        g_next++;
    }
    return 0;
}
extern "C" int OPS_GetDoubleInput(int *n, double *d)
{
    for (int i = 0; i < *n; i++) {
        char *end;
        if (g_next >= g_args.size())
            return -1;
        d[i] = strtod(g_args[g_next].c_str(), &end);
        if (*end)
            return -1;
        g_next++;
    }
    return 0;
}
extern "C" const char *OPS_GetString()
{
    return g_next < g_args.size() ? g_args[g_next++].c_str() : 0;
}

// ---- the driver ------------------------------------------------------------
int main(int argc, char **argv)
{
    drv_data d;
    if (argc < 5 || drv_read(argv[2], argv[3], &d) != 0) {
        fprintf(stderr, "usage: opensees_driver LuGre.so DATA.csv REPLAY.csv [--penalty ALPHA] "
                        "TAG sigma0 ...\n");
        return 2;
    }
    // --penalty ALPHA: the steps are solved as example.tcl's analysis solves
    // them (constraints Penalty ALPHA ALPHA, test NormDispIncr 1e-12 20,
    // algorithm Newton): node 1 held at 0 and node 2 at the record by
    // penalty springs, the material's strain u2 - u1 from the Newton
    // iterates of that two-equation system
    double alpha = 0.0;
    int a0 = 4;
    if (argc > 6 && strcmp(argv[4], "--penalty") == 0) {
        alpha = strtod(argv[5], 0);
        a0 = 6;
    }
    for (int i = a0; i < argc; i++)
        g_args.push_back(argv[i]);
    bool rate = false;
    for (size_t i = 0; i < g_args.size(); i++)
        if (g_args[i] == "rate")
            rate = true;
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_GLOBAL);
    if (!lib) {
        fprintf(stderr, "opensees_driver: %s\n", dlerror());
        return 2;
    }
    typedef void *(*ops_fn)(void);
    ops_fn f = (ops_fn)dlsym(lib, "OPS_LuGre");
    if (!f) {
        fprintf(stderr, "opensees_driver: no OPS_LuGre in %s\n", argv[1]);
        return 2;
    }
    UniaxialMaterial *proto = (UniaxialMaterial *)f();
    if (!proto) {
        fprintf(stderr, "opensees_driver: OPS_LuGre refused the arguments\n");
        return 1;
    }
    UniaxialMaterial *mat = proto->getCopy(); // what zeroLength keeps
    MemChannel chan;
    FEM_ObjectBroker broker;
    const char *zr[] = {"z"};
    Response *zresp = mat->setResponse(zr, 1, theErr);
    std::vector<double> F(d.n);
    int bad = 0;
    F[0] = mat->getStress();
    size_t k_revert = d.n / 4, k_send = d.n / 2;
    double zmax = 0.0, u1 = 0.0, u2 = 0.0; // the nodes start at rest at 0
    for (size_t i = 1; i < d.n; i++) {
        double h = d.t[i] - d.t[i - 1], x = d.x[i], rt = (x - d.x[i - 1]) / h;
        ops_Dt = h;
        if (alpha > 0.0) {
            // K dU = R, K = [[a + k, -k], [-k, a + k]], R = [F - a u1, a (x - u2) - F]
            int it;
            for (it = 0; it < 20; it++) {
                double e = u2 - u1, Fm, k, r1, r2, det, d1, d2;
                if (mat->setTrialStrain(e, rt) != 0)
                    bad |= 2;
                Fm = mat->getStress();
                k = mat->getTangent();
                r1 = Fm - alpha * u1;
                r2 = alpha * (x - u2) - Fm;
                det = (alpha + k) * (alpha + k) - k * k;
                d1 = ((alpha + k) * r1 + k * r2) / det;
                d2 = (k * r1 + (alpha + k) * r2) / det;
                u1 += d1;
                u2 += d2;
                if (sqrt(d1 * d1 + d2 * d2) < 1e-12)
                    break;
            }
            if (it == 20)
                bad |= 32; // no convergence in 20 iterations: the analysis fails
            mat->setTrialStrain(u2 - u1, rt);
            F[i] = mat->getStress();
            mat->commitState();
            if (zresp && zresp->getResponse() == 0)
                zmax = fmax(zmax, fabs(zresp->getInformation().theDouble));
            continue;
        }
        // Newton: a first iterate off the solution, then the converged one
        mat->setTrialStrain(x + 2e-5, rt);
        if (!(mat->getTangent() > -1e300))
            bad |= 1;
        mat->getStress();
        if (i == k_revert) {
            mat->revertToLastCommit(); // a step the analysis gives up on
            mat->setTrialStrain(x - 1e-4, rt);
            mat->revertToLastCommit();
        }
        if (mat->setTrialStrain(x, rt) != 0)
            bad |= 2;
        F[i] = mat->getStress();
        mat->getTangent();
        mat->commitState();
        if (zresp && zresp->getResponse() == 0)
            zmax = fmax(zmax, fabs(zresp->getInformation().theDouble));
        if (i == k_send) {
            // the element sent to another process and rebuilt there
            mat->setDbTag(7);
            if (mat->sendSelf(3, chan) != 0)
                bad |= 4;
            UniaxialMaterial *other = proto->getCopy();
            other->setDbTag(7);
            if (other->recvSelf(3, chan, broker) != 0)
                bad |= 8;
            delete zresp;
            delete mat;
            mat = other;
            zresp = mat->setResponse(zr, 1, theErr);
        }
    }
    mat->Print(theErr, 0);
    double e = drv_error(&d, F.data());
    printf("OpenSees material (stand-in of v3.7.1, -velocity %s%s): max |F - replay| / peak = "
           "%.3g over %zu steps; max |z| %.3g m%s\n",
           rate ? "rate" : "difference", alpha > 0 ? ", Penalty static analysis" : "", e,
           d.n - 1, zmax, bad ? " (protocol checks FAILED)" : "");
    if (!(zmax > 0.0))
        bad |= 16;
    delete zresp;
    delete mat;
    delete proto;
    drv_free(&d);
    return e <= 1e-9 && !bad ? 0 : 1;
}
