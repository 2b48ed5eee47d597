/* Headers the project binds itself (sundials-sys 0.6 binds CVODE, vectors, matrices and
 * linear solvers, but no ARKODE header). build.rs runs bindgen over this file and keeps only
 * ERKStep, ARKStep and the ARKODE constants; the SUNDIALS core types come from sundials-sys. */
#include <arkode/arkode_erkstep.h>
#include <arkode/arkode_arkstep.h>
#include <sundials/sundials_config.h>
