/* fracporo C shim: what bindgen cannot see (macros, static inline functions, globals). */
#ifndef FRACPORO_SHIM_H
#define FRACPORO_SHIM_H
#include <petscsnes.h>

/* PETSC_COMM_WORLD is a global that must be set before PetscInitialize. */
void fp_set_comm_world(MPI_Comm comm);
/* PetscFree is a macro over PetscFreeA. */
PetscErrorCode fp_free(void *ptr);
/* PetscLogEventBegin/End are macros. */
PetscErrorCode fp_log_event_begin(PetscLogEvent e);
PetscErrorCode fp_log_event_end(PetscLogEvent e);
/* Error handling: return codes instead of printing a traceback; recover the last message. */
PetscErrorCode fp_push_return_error_handler(void);
/* Copies the most recent specific error message (or the generic text for `code`) into buf. */
void fp_error_message(PetscErrorCode code, char *buf, size_t len);
/* PETSC_VIEWER_STDOUT_WORLD is a macro. */
PetscViewer fp_viewer_stdout_world(void);
/* Compile-time facts, checked from Rust. */
int fp_scalar_is_real_double(void);
int fp_int_size(void);
/* PC type "fpframe" (frame_pc.c): registration, and the rotation it uses (NULL releases it). */
PetscErrorCode fp_frame_register(void);
PetscErrorCode fp_frame_set_rotation(Mat R);
/* PC type "fpsa" (sa_pc.c): registration, and the tentative prolongators it uses (n = 0 releases). */
PetscErrorCode fp_sa_register(void);
PetscErrorCode fp_sa_set_tentative(PetscInt n, Mat *T);
/* The registered type names of a class, "ksp", "pc", "snes" or "linesearch" (its package is
 * initialized first): *names is a PetscMalloc'ed array (free it with fp_free) of PETSc's own strings;
 * *n = 0 for another class. */
PetscErrorCode fp_type_names(const char *cls, const char ***names, int *n);
/* Faults in the pages wholly inside [ptr, ptr + len) for writing in one system call (madvise
 * MADV_POPULATE_WRITE), contents unchanged; 0 or the errno (EINVAL before Linux 5.14). */
int fp_prefault(void *ptr, size_t len);
#endif

/* SIGINT and SIGTERM set a flag (fp_caught_signal) instead of ending the process; a second one
   ends it as the default action would. Returns 0 on success. */
int fp_catch_termination(void);
int fp_caught_signal(void);
