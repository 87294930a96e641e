/* stand-in (see README.md), after OpenSees v3.7.1 SRC/api/elementAPI.h: the
 * input functions a material's OPS_ function calls, with their link names */
#ifndef _eleAPI
#define _eleAPI
#define OPS_GetIntInput ops_getintinput_
#define OPS_GetDoubleInput ops_getdoubleinput_
#define OPS_GetString ops_getstring
#include <OPS_Globals.h>
extern "C" int OPS_GetNumRemainingInputArgs();
extern "C" int OPS_ResetCurrentInputArg(int cArg);
extern "C" int OPS_GetIntInput(int *numData, int *data);
extern "C" int OPS_GetDoubleInput(int *numData, double *data);
extern "C" const char *OPS_GetString();
#endif
