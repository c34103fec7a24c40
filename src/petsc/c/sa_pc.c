/* fracporo's PC type "fpsa": smoothed aggregation multigrid whose aggregates come from the mesh graph
 * of the split-node displacement field, given by fracporo as tentative prolongators T_k (one per level,
 * piecewise rigid-body modes on each aggregate). The node copies on the two faces of a fracture share
 * no triangle, so no aggregate straddles a fracture, and a jump across a fracture (sliding, opening)
 * is represented on every level. Hypre's and GAMG's aggregates follow the matrix graph, where the
 * normal spring kn couples the copies: with stiff kn and free sliding on inclined fractures they need
 * 40 to 70 CG iterations on the four-fractures scene and grow with the mesh (docs/performance.md).
 *
 * At set-up (numeric products only when the operator keeps its pattern), for k = 0, 1, ...: P_k = (I - w_k D_k^-1 A_k) T_k with w_k = omega / rho(D_k^-1 A_k)
 * (rho from a Rayleigh-quotient power iteration), A_{k+1} = P_k^T A_k P_k. The hierarchy goes to an
 * inner PCMG (options prefix <prefix>fpsa_; defaults: one symmetric SOR sweep before and after on every
 * level, -pc_fpsa_fine_sweeps on the finest, LU on the coarsest, PETSc's redundant LU in parallel), so
 * every PCMG option applies.
 *
 * A registered PC type, like "fpframe" (frame_pc.c), so that the options database selects it for the
 * "u" split of a field split (-fieldsplit_u_pc_type fpsa) or a whole mechanics system (-pc_type fpsa). */
#include "shim.h"
#include <petsc/private/pcimpl.h>

/* The tentative prolongators of the current run (one scene per process), set by fracporo. */
static Mat     *fp_sa_tentative = NULL;
static PetscInt fp_sa_levels    = 0;

typedef struct {
  PetscInt  nl;    /* number of prolongators */
  Mat      *T;     /* references to the tentative prolongators */
  Mat      *P;     /* smoothed prolongators (owned) */
  Mat      *A;     /* A[0] = pc->pmat (not owned), A[1..nl] Galerkin operators (owned) */
  Mat       Afrom; /* the operator the hierarchy was built from (not referenced) */
  PC        mg;    /* the inner PCMG */
  PetscReal omega; /* prolongator smoothing weight times rho^-1; 0: unsmoothed aggregation */
  PetscInt  power; /* power iterations for rho */
  PetscInt  fine;  /* smoother iterations on the finest level (one on the others) */
} PC_FpSA;

PetscErrorCode fp_sa_set_tentative(PetscInt n, Mat *T)
{
  PetscInt i;

  PetscFunctionBeginUser;
  for (i = 0; i < n; i++) PetscCall(PetscObjectReference((PetscObject)T[i]));
  for (i = 0; i < fp_sa_levels; i++) PetscCall(MatDestroy(&fp_sa_tentative[i]));
  PetscCall(PetscFree(fp_sa_tentative));
  fp_sa_levels = 0;
  if (n > 0) {
    PetscCall(PetscMalloc1(n, &fp_sa_tentative));
    for (i = 0; i < n; i++) fp_sa_tentative[i] = T[i];
    fp_sa_levels = n;
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode FpSAFreeHierarchy(PC_FpSA *sa)
{
  PetscInt k;

  PetscFunctionBegin;
  if (sa->P) {
    for (k = 0; k < sa->nl; k++) PetscCall(MatDestroy(&sa->P[k]));
    PetscCall(PetscFree(sa->P));
  }
  if (sa->A) {
    for (k = 1; k <= sa->nl; k++) PetscCall(MatDestroy(&sa->A[k]));
    PetscCall(PetscFree(sa->A));
  }
  PetscCall(PCDestroy(&sa->mg));
  sa->Afrom = NULL;
  PetscFunctionReturn(0);
}

static PetscErrorCode PCReset_FpSA(PC pc)
{
  PC_FpSA *sa = (PC_FpSA *)pc->data;
  PetscInt k;

  PetscFunctionBegin;
  PetscCall(FpSAFreeHierarchy(sa));
  if (sa->T) {
    for (k = 0; k < sa->nl; k++) PetscCall(MatDestroy(&sa->T[k]));
    PetscCall(PetscFree(sa->T));
  }
  sa->nl = 0;
  PetscFunctionReturn(0);
}

static PetscErrorCode PCDestroy_FpSA(PC pc)
{
  PetscFunctionBegin;
  PetscCall(PCReset_FpSA(pc));
  PetscCall(PetscFree(pc->data));
  PetscFunctionReturn(0);
}

/* The largest eigenvalue of D^-1 A (A symmetric positive definite, D its diagonal): the largest
 * Rayleigh quotient x^T A x / x^T D x met in `its` steps of the power iteration x <- D^-1 A x. */
static PetscErrorCode FpSARho(Mat A, Vec dinv, PetscInt its, PetscReal *rho)
{
  Vec         x, y, dx;
  PetscRandom rnd;
  PetscReal   best = 0.0;
  PetscScalar xax, xdx;
  PetscInt    i;

  PetscFunctionBegin;
  PetscCall(MatCreateVecs(A, &x, &y));
  PetscCall(VecDuplicate(x, &dx));
  PetscCall(PetscRandomCreate(PetscObjectComm((PetscObject)A), &rnd));
  PetscCall(PetscRandomSetInterval(rnd, 0.5, 1.5));
  PetscCall(VecSetRandom(x, rnd));
  PetscCall(PetscRandomDestroy(&rnd));
  for (i = 0; i < its; i++) {
    PetscCall(MatMult(A, x, y));
    PetscCall(VecPointwiseDivide(dx, x, dinv)); /* D x */
    PetscCall(VecDot(x, y, &xax));
    PetscCall(VecDot(x, dx, &xdx));
    if (PetscRealPart(xdx) > 0.0) best = PetscMax(best, PetscRealPart(xax) / PetscRealPart(xdx));
    PetscCall(VecPointwiseMult(x, y, dinv));
    {
      PetscReal nrm;
      PetscCall(VecNorm(x, NORM_2, &nrm));
      if (nrm == 0.0) break;
      PetscCall(VecScale(x, 1.0 / nrm));
    }
  }
  PetscCall(VecDestroy(&x));
  PetscCall(VecDestroy(&y));
  PetscCall(VecDestroy(&dx));
  *rho = best;
  PetscFunctionReturn(0);
}

/* P = (I - w D^-1 A) T, w = omega / rho(D^-1 A); with `reuse`, into the P of an earlier call for an
 * operator of the same pattern (numeric product only). */
static PetscErrorCode FpSASmooth(Mat A, Mat T, PetscReal omega, PetscInt its, PetscBool reuse, Mat *P)
{
  Vec       d;
  PetscReal rho = 0.0;

  PetscFunctionBegin;
  if (omega == 0.0) {
    if (!reuse) PetscCall(MatDuplicate(T, MAT_COPY_VALUES, P));
    PetscFunctionReturn(0);
  }
  PetscCall(MatCreateVecs(A, NULL, &d));
  PetscCall(MatGetDiagonal(A, d));
  {
    PetscScalar *v;
    PetscInt     n, i;
    PetscCall(VecGetLocalSize(d, &n));
    PetscCall(VecGetArray(d, &v));
    for (i = 0; i < n; i++) v[i] = PetscRealPart(v[i]) > 0.0 ? 1.0 / v[i] : 1.0;
    PetscCall(VecRestoreArray(d, &v));
  }
  PetscCall(FpSARho(A, d, its, &rho));
  /* T's pattern is a subset of A T's (A has its whole diagonal), so the AXPY below keeps the
   * product's pattern and a later numeric product can reuse it. */
  PetscCall(MatMatMult(A, T, reuse ? MAT_REUSE_MATRIX : MAT_INITIAL_MATRIX, PETSC_DEFAULT, P));
  PetscCall(MatDiagonalScale(*P, d, NULL));
  PetscCall(MatScale(*P, rho > 0.0 ? -omega / rho : 0.0));
  PetscCall(MatAXPY(*P, 1.0, T, SUBSET_NONZERO_PATTERN));
  PetscCall(VecDestroy(&d));
  PetscFunctionReturn(0);
}

static PetscErrorCode PCSetUp_FpSA(PC pc)
{
  PC_FpSA    *sa = (PC_FpSA *)pc->data;
  Mat         A  = pc->pmat;
  PetscInt    mt, ma, k, l;
  PetscBool   reuse;
  const char *prefix;
  MPI_Comm    comm = PetscObjectComm((PetscObject)pc);

  PetscFunctionBegin;
  if (!sa->T) {
    PetscCheck(fp_sa_levels > 0, comm, PETSC_ERR_ARG_WRONGSTATE,
               "PC type fpsa needs the aggregates of the displacement mesh, which fracporo builds only for scenes with "
               "mechanics; choose another PC type (e.g. -fieldsplit_u_pc_type hypre)");
    PetscCall(PetscMalloc1(fp_sa_levels, &sa->T));
    for (k = 0; k < fp_sa_levels; k++) {
      PetscCall(PetscObjectReference((PetscObject)fp_sa_tentative[k]));
      sa->T[k] = fp_sa_tentative[k];
    }
    sa->nl = fp_sa_levels;
  }
  PetscCall(MatGetLocalSize(sa->T[0], &mt, NULL));
  PetscCall(MatGetLocalSize(A, &ma, NULL));
  PetscCheck(mt == ma, comm, PETSC_ERR_ARG_SIZ,
             "PC type fpsa: the aggregates cover %" PetscInt_FMT " local displacement unknowns but the operator has %" PetscInt_FMT
             " local rows; use it on the displacement block only (-fieldsplit_u_pc_type fpsa, or -pc_type fpsa in mechanics-only scenes)",
             mt, ma);
  /* A new operator of the same pattern (a new time-step size, a Newton step) reuses the symbolic
   * products and the inner PCMG; anything else rebuilds the hierarchy. */
  reuse = (PetscBool)(sa->mg && sa->Afrom == A && pc->flag != DIFFERENT_NONZERO_PATTERN);
  if (!reuse) {
    PetscCall(FpSAFreeHierarchy(sa));
    PetscCall(PetscCalloc1(sa->nl, &sa->P));
    PetscCall(PetscCalloc1(sa->nl + 1, &sa->A));
    sa->A[0] = A;
    sa->Afrom = A;
  }
  for (k = 0; k < sa->nl; k++) {
    PetscCall(FpSASmooth(sa->A[k], sa->T[k], sa->omega, sa->power, reuse, &sa->P[k]));
    PetscCall(MatPtAP(sa->A[k], sa->P[k], reuse ? MAT_REUSE_MATRIX : MAT_INITIAL_MATRIX, 2.0, &sa->A[k + 1]));
  }
  if (reuse) {
    PetscCall(PCSetUp(sa->mg));
    PetscFunctionReturn(0);
  }

  PetscCall(PCCreate(comm, &sa->mg));
  PetscCall(PetscObjectIncrementTabLevel((PetscObject)sa->mg, (PetscObject)pc, 1));
  PetscCall(PCGetOptionsPrefix(pc, &prefix));
  PetscCall(PCSetOptionsPrefix(sa->mg, prefix));
  PetscCall(PCAppendOptionsPrefix(sa->mg, "fpsa_"));
  PetscCall(PCSetType(sa->mg, PCMG));
  PetscCall(PCMGSetLevels(sa->mg, sa->nl + 1, NULL));
  PetscCall(PCMGSetGalerkin(sa->mg, PC_MG_GALERKIN_NONE));
  PetscCall(PCSetOperators(sa->mg, pc->mat, pc->pmat));
  for (l = 0; l <= sa->nl; l++) {
    /* PCMG level l (0 = coarsest) holds A[nl - l]. */
    KSP      ksp;
    PC       spc;
    Mat      Al = sa->A[sa->nl - l];
    if (l > 0) PetscCall(PCMGSetInterpolation(sa->mg, l, sa->P[sa->nl - l]));
    if (l == 0) {
      PetscCall(PCMGGetCoarseSolve(sa->mg, &ksp));
      PetscCall(KSPSetOperators(ksp, Al, Al));
      continue;
    }
    PetscCall(PCMGGetSmoother(sa->mg, l, &ksp));
    if (l == sa->nl) PetscCall(KSPSetOperators(ksp, pc->mat, pc->pmat));
    else PetscCall(KSPSetOperators(ksp, Al, Al));
    PetscCall(KSPSetType(ksp, KSPRICHARDSON));
    PetscCall(KSPSetTolerances(ksp, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT, l == sa->nl ? sa->fine : 1));
    PetscCall(KSPSetNormType(ksp, KSP_NORM_NONE));
    PetscCall(KSPGetPC(ksp, &spc));
    PetscCall(PCSetType(spc, PCSOR));
  }
  PetscCall(PCSetFromOptions(sa->mg));
  PetscCall(PCSetUp(sa->mg));
  PetscFunctionReturn(0);
}

static PetscErrorCode PCApply_FpSA(PC pc, Vec x, Vec y)
{
  PC_FpSA *sa = (PC_FpSA *)pc->data;

  PetscFunctionBegin;
  PetscCall(PCApply(sa->mg, x, y));
  PetscFunctionReturn(0);
}

static PetscErrorCode PCApplyTranspose_FpSA(PC pc, Vec x, Vec y)
{
  PC_FpSA *sa = (PC_FpSA *)pc->data;

  PetscFunctionBegin;
  PetscCall(PCApplyTranspose(sa->mg, x, y));
  PetscFunctionReturn(0);
}

static PetscErrorCode PCSetFromOptions_FpSA(PC pc, PetscOptionItems *PetscOptionsObject)
{
  PC_FpSA *sa = (PC_FpSA *)pc->data;

  PetscFunctionBegin;
  PetscOptionsHeadBegin(PetscOptionsObject, "fracporo smoothed aggregation (fpsa) options");
  PetscCall(PetscOptionsReal("-pc_fpsa_omega", "prolongator smoothing weight over rho(D^-1 A); 0: plain aggregation", "", sa->omega, &sa->omega, NULL));
  PetscCall(PetscOptionsInt("-pc_fpsa_power_its", "power iterations for rho(D^-1 A)", "", sa->power, &sa->power, NULL));
  PetscCall(PetscOptionsInt("-pc_fpsa_fine_sweeps", "smoother iterations on the finest level (one on the coarser ones; <prefix>fpsa_mg_levels_ksp_max_it sets every level)", "", sa->fine, &sa->fine, NULL));
  PetscOptionsHeadEnd();
  PetscCheck(sa->omega >= 0.0 && sa->omega < 2.0, PetscObjectComm((PetscObject)pc), PETSC_ERR_ARG_OUTOFRANGE,
             "-pc_fpsa_omega %g is outside [0, 2); give e.g. -pc_fpsa_omega 1.3333 (the default)", (double)sa->omega);
  PetscCheck(sa->power >= 1, PetscObjectComm((PetscObject)pc), PETSC_ERR_ARG_OUTOFRANGE,
             "-pc_fpsa_power_its %" PetscInt_FMT " must be at least 1; give e.g. -pc_fpsa_power_its 20 (the default)", sa->power);
  PetscCheck(sa->fine >= 1, PetscObjectComm((PetscObject)pc), PETSC_ERR_ARG_OUTOFRANGE,
             "-pc_fpsa_fine_sweeps %" PetscInt_FMT " must be at least 1; give e.g. -pc_fpsa_fine_sweeps 2", sa->fine);
  PetscFunctionReturn(0);
}

static PetscErrorCode PCView_FpSA(PC pc, PetscViewer viewer)
{
  PC_FpSA  *sa = (PC_FpSA *)pc->data;
  PetscBool ascii;
  PetscInt  k, m, n;

  PetscFunctionBegin;
  PetscCall(PetscObjectTypeCompare((PetscObject)viewer, PETSCVIEWERASCII, &ascii));
  if (ascii) {
    PetscCall(PetscViewerASCIIPrintf(viewer, "  smoothed aggregation on the mesh graph of the split displacement field, %" PetscInt_FMT " coarse levels, omega %g, %" PetscInt_FMT " smoother iterations on the finest level\n",
                                     sa->nl, (double)sa->omega, sa->fine));
    if (sa->A) {
      for (k = 0; k <= sa->nl; k++) {
        PetscCall(MatGetSize(sa->A[k], &m, &n));
        PetscCall(PetscViewerASCIIPrintf(viewer, "    level %" PetscInt_FMT ": %" PetscInt_FMT " unknowns\n", k, m));
      }
    }
    if (sa->mg) {
      PetscCall(PetscViewerASCIIPushTab(viewer));
      PetscCall(PCView(sa->mg, viewer));
      PetscCall(PetscViewerASCIIPopTab(viewer));
    }
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode PCCreate_FpSA(PC pc)
{
  PC_FpSA *sa;

  PetscFunctionBegin;
  PetscCall(PetscNew(&sa));
  sa->omega               = 4.0 / 3.0;
  sa->power               = 20;
  sa->fine                = 1;
  pc->data                = (void *)sa;
  pc->ops->setup          = PCSetUp_FpSA;
  pc->ops->apply          = PCApply_FpSA;
  pc->ops->applytranspose = PCApplyTranspose_FpSA;
  pc->ops->reset          = PCReset_FpSA;
  pc->ops->destroy        = PCDestroy_FpSA;
  pc->ops->view           = PCView_FpSA;
  pc->ops->setfromoptions = PCSetFromOptions_FpSA;
  PetscFunctionReturn(0);
}

PetscErrorCode fp_sa_register(void) { return PCRegister("fpsa", PCCreate_FpSA); }
