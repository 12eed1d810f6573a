/* A small FMI 3.0 co-simulation frame for LS-BUS Network FMUs in C99 (docs/fmi.md).
 *
 * fmi3_cs.c implements every function of fmi3Functions.h: the mode checks, the calls that are
 * not supported (they return fmi3Error with a log line) and the array loops; an FMU's own
 * file implements the app_* hooks below for its variables and its behaviour.  Used by the
 * dct-hil test node (tests/fmi/can_node) and the C example TCU's FMU (examples/c_tcu).
 */
#ifndef FMI3_CS_H
#define FMI3_CS_H

#include <stdbool.h>
#include <stddef.h>

#include "fmi3Functions.h"

typedef enum { MODE_INSTANTIATED, MODE_CONFIGURATION, MODE_INIT, MODE_EVENT, MODE_STEP, MODE_TERMINATED } fmu_mode;

typedef struct fmu_instance {
    fmu_mode mode;
    double time;
    char *name;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
    bool logging;
    void *app;
} fmu_instance;

/* printf-style log line through the importer's callback (when logging is on). */
void fmu_log(fmu_instance *inst, fmi3Status status, const char *category, const char *fmt, ...);

/* ---- hooks every FMU implements ---- */
void *app_new(fmu_instance *inst);
void app_free(void *app);
fmi3Status app_enter_initialization(fmu_instance *inst, double start_time);
fmi3Status app_exit_initialization(fmu_instance *inst);
/* Advance from inst->time by h; set *event when Tx operations wait (Event Mode needed). */
fmi3Status app_do_step(fmu_instance *inst, double t, double h, bool *event);
/* End of an Event Mode iteration: Rx handled, Tx read; *more asks for another iteration. */
fmi3Status app_update(fmu_instance *inst, bool *more, bool *terminate);
/* Variables: each returns fmi3OK, or fmi3Error for a value reference it does not have. */
fmi3Status app_get_float64(fmu_instance *inst, fmi3ValueReference vr, double *value);
fmi3Status app_set_float64(fmu_instance *inst, fmi3ValueReference vr, double value);
fmi3Status app_get_boolean(fmu_instance *inst, fmi3ValueReference vr, bool *value);
fmi3Status app_set_boolean(fmu_instance *inst, fmi3ValueReference vr, bool value);
fmi3Status app_get_binary(fmu_instance *inst, fmi3ValueReference vr, const fmi3Byte **value, size_t *size);
fmi3Status app_set_binary(fmu_instance *inst, fmi3ValueReference vr, const fmi3Byte *value, size_t size);
fmi3Status app_get_clock(fmu_instance *inst, fmi3ValueReference vr, bool *active);
fmi3Status app_set_clock(fmu_instance *inst, fmi3ValueReference vr, bool active);

#endif /* FMI3_CS_H */
