/* stand-in (see README.md), after OpenSees v3.7.1 SRC/OPS_Globals.h */
#ifndef _OPS_Globals_h
#define _OPS_Globals_h
#include <OPS_Stream.h>
extern OPS_Stream *opserrPtr;
#define opserr (*opserrPtr)
#define endln "\n"
extern double ops_Dt; /* current delta T for current domain doing an update */
#endif
