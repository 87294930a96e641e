/* lugrefit — private: registry helpers used by the model parser. */
#ifndef LF_MODEL_REGISTRY_PRIV_H
#define LF_MODEL_REGISTRY_PRIV_H

#include <stddef.h>

#include "lugrefit/effect.h"

/* The built-in effect by name, or NULL. */
const lf_effect_type *lf_builtin_effect_find(const char *name);

/* "a, b, c": the names reg knows (NULL = the built-ins) into buf. */
void lf_registry_names(const lf_registry *reg, char *buf, size_t size);

#endif
