/*
 * smcosim: what every FMI 2.0 wrapper of the project includes first (fmus/c/*.c): the C
 * headers, the FMI 2.0 functions header, and the instance modes. The functions the wrappers
 * share are in smc_fmi2_shared.h, included after the wrapper has defined Snapshot and Model.
 */
#ifndef SMC_FMI2_TYPES_H
#define SMC_FMI2_TYPES_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

typedef enum {
    MODE_INSTANTIATED,
    MODE_INIT,
    MODE_EVENT,      /* model exchange: event mode */
    MODE_CONTINUOUS, /* model exchange: continuous-time mode */
    MODE_STEP,       /* co-simulation: step mode */
    MODE_TERMINATED,
    MODE_ERROR
} Mode;

/* The fields every Model starts with after its Snapshot s: the instance, and CasADi's work
   memory (sized by the wrapper's smc_alloc_work). */
#define SMC_INSTANCE_FIELDS                                                                       \
    fmi2Type type;                                                                                \
    char *name;                                                                                   \
    fmi2CallbackFunctions cb;                                                                     \
    int logging_on;                                                                               \
    const casadi_real **arg;                                                                      \
    casadi_real **res;                                                                            \
    casadi_int *iw;                                                                               \
    casadi_real *w;

#endif
