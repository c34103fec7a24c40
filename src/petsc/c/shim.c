#include "shim.h"
#include <string.h>

static char fp_last_message[4096];

void fp_set_comm_world(MPI_Comm comm) { PETSC_COMM_WORLD = comm; }

PetscErrorCode fp_free(void *ptr) { return PetscFree(ptr); }

PetscErrorCode fp_log_event_begin(PetscLogEvent e) { return PetscLogEventBegin(e, 0, 0, 0, 0); }
PetscErrorCode fp_log_event_end(PetscLogEvent e) { return PetscLogEventEnd(e, 0, 0, 0, 0); }

/* Records the first (innermost) message of an error chain; PETSc then returns the code up the stack. */
static PetscErrorCode fp_error_handler(MPI_Comm comm, int line, const char *fun, const char *file, PetscErrorCode n,
                                       PetscErrorType p, const char *mess, void *ctx)
{
  (void)comm; (void)ctx;
  if (p == PETSC_ERROR_INITIAL) {
    const char *text = NULL;
    PetscErrorMessage(n, &text, NULL);
    snprintf(fp_last_message, sizeof fp_last_message, "%s%s%s (in %s, %s:%d)", text ? text : "PETSc error",
             (mess && mess[0]) ? ": " : "", (mess && mess[0]) ? mess : "", fun ? fun : "?", file ? file : "?", line);
  }
  return n;
}

PetscErrorCode fp_push_return_error_handler(void) { return PetscPushErrorHandler(fp_error_handler, NULL); }

void fp_error_message(PetscErrorCode code, char *buf, size_t len)
{
  if (len == 0) return;
  if (fp_last_message[0]) {
    strncpy(buf, fp_last_message, len - 1);
    buf[len - 1] = 0;
    fp_last_message[0] = 0;
  } else {
    const char *text = NULL;
    PetscErrorMessage(code, &text, NULL);
    snprintf(buf, len, "%s (code %d)", text ? text : "PETSc error", (int)code);
  }
}

PetscErrorCode fp_type_names(const char *cls, const char ***names, int *n)
{
  PetscFunctionList list = NULL;
  *names = NULL;
  *n     = 0;
  if (!strcmp(cls, "ksp")) {
    PetscCall(KSPInitializePackage());
    list = KSPList;
  } else if (!strcmp(cls, "pc")) {
    PetscCall(PCInitializePackage());
    list = PCList;
  } else if (!strcmp(cls, "snes")) {
    PetscCall(SNESInitializePackage());
    list = SNESList;
  } else if (!strcmp(cls, "linesearch")) {
    PetscCall(SNESInitializePackage());
    list = SNESLineSearchList;
  }
  if (!list) return 0;
  return PetscFunctionListGet(list, names, n);
}

PetscViewer fp_viewer_stdout_world(void) { return PETSC_VIEWER_STDOUT_WORLD; }

int fp_scalar_is_real_double(void)
{
#if defined(PETSC_USE_COMPLEX) || !defined(PETSC_USE_REAL_DOUBLE)
  return 0;
#else
  return 1;
#endif
}

int fp_int_size(void) { return (int)sizeof(PetscInt); }

#include <errno.h>
#include <stdint.h>
#include <sys/mman.h>
#include <unistd.h>
#ifndef MADV_POPULATE_WRITE
#define MADV_POPULATE_WRITE 23 /* Linux 5.14; older kernels answer EINVAL */
#endif
int fp_prefault(void *ptr, size_t len)
{
  uintptr_t page = (uintptr_t)sysconf(_SC_PAGESIZE);
  /* Only the pages wholly inside the range: the ends stay to be touched as usual. */
  uintptr_t a = ((uintptr_t)ptr + page - 1) & ~(page - 1);
  uintptr_t e = ((uintptr_t)ptr + len) & ~(page - 1);
  if (e <= a) return 0;
  return madvise((void *)a, e - a, MADV_POPULATE_WRITE) == 0 ? 0 : errno;
}

/* ---- Termination signals: caught once, so that a run can stop between steps and say so. ---- */
#include <signal.h>
#include <string.h>

static volatile sig_atomic_t fp_signal = 0;

static void fp_on_termination(int sig)
{
    if (fp_signal) {
        /* A second signal: end now, as the default action would. */
        signal(sig, SIG_DFL);
        raise(sig);
        return;
    }
    fp_signal = sig;
}

int fp_catch_termination(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = fp_on_termination;
    sigemptyset(&sa.sa_mask);
    if (sigaction(SIGINT, &sa, NULL) != 0 || sigaction(SIGTERM, &sa, NULL) != 0)
        return 1;
    return 0;
}

int fp_caught_signal(void) { return fp_signal; }
