/* fracporo's PC type "fpframe": preconditions A by R P(R^T A R) R^T, with R an orthogonal change of
 * basis given by fracporo (block-diagonal 2x2 rotations of the displacement unknowns of fracture node
 * copies into the frame (t, n) of their fracture, identity elsewhere) and P an inner PC (default
 * hypre BoomerAMG, options prefix <prefix>rot_). In the rotated unknowns the stiff normal spring of a
 * fracture face, kn (un_a - un_b)^2, couples equal unknowns, which unknown-based systems AMG keeps;
 * in x/y it couples ux and uy of the two copies and AMG drops it (docs/performance.md, ARCHITECTURE.md).
 *
 * A PC type (registered with PCRegister) rather than a PCSHELL so that the options database selects it
 * anywhere, e.g. for the "u" split of a field split (-fieldsplit_u_pc_type fpframe) whose sub-PCs are
 * created and set up inside PETSc. Written in C because a registered type fills the private ops table. */
#include "shim.h"
#include <petsc/private/pcimpl.h>

/* The rotation of the current run (one scene per process), set by fracporo before the solve. */
static Mat fp_frame_rotation = NULL;

typedef struct {
  Mat R;     /* the rotation (a reference to fp_frame_rotation at the first set-up) */
  Mat B;     /* R^T A R */
  Mat Afrom; /* the operator B was computed from (not referenced) */
  PC  inner; /* P */
  Vec xr, yr;
} PC_FpFrame;

PetscErrorCode fp_frame_set_rotation(Mat R)
{
  PetscFunctionBeginUser;
  if (R) PetscCall(PetscObjectReference((PetscObject)R));
  PetscCall(MatDestroy(&fp_frame_rotation));
  fp_frame_rotation = R;
  PetscFunctionReturn(0);
}

static PetscErrorCode PCReset_FpFrame(PC pc)
{
  PC_FpFrame *fr = (PC_FpFrame *)pc->data;

  PetscFunctionBegin;
  PetscCall(MatDestroy(&fr->B));
  PetscCall(VecDestroy(&fr->xr));
  PetscCall(VecDestroy(&fr->yr));
  PetscCall(MatDestroy(&fr->R));
  fr->Afrom = NULL;
  if (fr->inner) PetscCall(PCReset(fr->inner));
  PetscFunctionReturn(0);
}

static PetscErrorCode PCDestroy_FpFrame(PC pc)
{
  PC_FpFrame *fr = (PC_FpFrame *)pc->data;

  PetscFunctionBegin;
  PetscCall(PCReset_FpFrame(pc));
  PetscCall(PCDestroy(&fr->inner));
  PetscCall(PetscFree(pc->data));
  PetscFunctionReturn(0);
}

/* R^T v for each vector of A's near-null space, attached to B (used by the inner PC if it wants). */
static PetscErrorCode FpFrameRotateNearNullSpace(PC_FpFrame *fr, Mat A)
{
  MatNullSpace nns, rot;
  PetscBool    has_const;
  PetscInt     n, i;
  const Vec   *vecs;
  Vec         *w;

  PetscFunctionBegin;
  PetscCall(MatGetNearNullSpace(A, &nns));
  if (!nns) PetscFunctionReturn(0);
  PetscCall(MatNullSpaceGetVecs(nns, &has_const, &n, &vecs));
  PetscCall(PetscMalloc1(n, &w));
  for (i = 0; i < n; i++) {
    PetscCall(MatCreateVecs(fr->R, &w[i], NULL));
    PetscCall(MatMultTranspose(fr->R, vecs[i], w[i]));
  }
  PetscCall(MatNullSpaceCreate(PetscObjectComm((PetscObject)A), has_const, n, w, &rot));
  PetscCall(MatSetNearNullSpace(fr->B, rot));
  PetscCall(MatNullSpaceDestroy(&rot));
  for (i = 0; i < n; i++) PetscCall(VecDestroy(&w[i]));
  PetscCall(PetscFree(w));
  PetscFunctionReturn(0);
}

static PetscErrorCode PCSetUp_FpFrame(PC pc)
{
  PC_FpFrame *fr = (PC_FpFrame *)pc->data;
  Mat         A  = pc->pmat;
  PetscInt    mr, ma, bs;
  const char *prefix;

  PetscFunctionBegin;
  if (!fr->R) {
    PetscCheck(fp_frame_rotation, PetscObjectComm((PetscObject)pc), PETSC_ERR_ARG_WRONGSTATE,
               "PC type fpframe needs the fracture-frame rotation, which fracporo builds only for scenes with split-node "
               "fractures and mechanics; choose another PC type (e.g. -fieldsplit_u_pc_type hypre)");
    PetscCall(PetscObjectReference((PetscObject)fp_frame_rotation));
    fr->R = fp_frame_rotation;
  }
  PetscCall(MatGetLocalSize(fr->R, &mr, NULL));
  PetscCall(MatGetLocalSize(A, &ma, NULL));
  PetscCheck(mr == ma, PetscObjectComm((PetscObject)pc), PETSC_ERR_ARG_SIZ,
             "PC type fpframe: the fracture-frame rotation has %" PetscInt_FMT " local rows but the operator has %" PetscInt_FMT
             "; use it on the displacement block only (-fieldsplit_u_pc_type fpframe, or -pc_type fpframe in mechanics-only scenes)",
             mr, ma);
  if (fr->B && (fr->Afrom != A || pc->flag == DIFFERENT_NONZERO_PATTERN)) {
    PetscCall(MatDestroy(&fr->B));
    PetscCall(VecDestroy(&fr->xr));
    PetscCall(VecDestroy(&fr->yr));
  }
  if (!fr->B) {
    PetscCall(MatPtAP(A, fr->R, MAT_INITIAL_MATRIX, 1.5, &fr->B));
    PetscCall(MatGetBlockSize(A, &bs));
    PetscCall(MatSetBlockSize(fr->B, bs));
    PetscCall(MatCreateVecs(fr->B, &fr->xr, &fr->yr));
    fr->Afrom = A;
  } else {
    PetscCall(MatPtAP(A, fr->R, MAT_REUSE_MATRIX, 1.5, &fr->B));
  }
  PetscCall(FpFrameRotateNearNullSpace(fr, A));
  if (!fr->inner) {
    PetscCall(PCCreate(PetscObjectComm((PetscObject)pc), &fr->inner));
    PetscCall(PetscObjectIncrementTabLevel((PetscObject)fr->inner, (PetscObject)pc, 1));
    PetscCall(PCGetOptionsPrefix(pc, &prefix));
    PetscCall(PCSetOptionsPrefix(fr->inner, prefix));
    PetscCall(PCAppendOptionsPrefix(fr->inner, "rot_"));
    PetscCall(PCSetType(fr->inner, PCHYPRE));
    PetscCall(PCSetOperators(fr->inner, fr->B, fr->B));
    PetscCall(PCSetFromOptions(fr->inner));
  } else {
    PetscCall(PCSetOperators(fr->inner, fr->B, fr->B));
  }
  PetscCall(PCSetUp(fr->inner));
  PetscFunctionReturn(0);
}

/* y = R P(R^T x), or with P^T for the transpose (R is orthogonal: the same R on both sides). */
static PetscErrorCode FpFrameApply(PC pc, Vec x, Vec y, PetscBool transpose)
{
  PC_FpFrame *fr = (PC_FpFrame *)pc->data;

  PetscFunctionBegin;
  PetscCall(MatMultTranspose(fr->R, x, fr->xr));
  if (transpose) PetscCall(PCApplyTranspose(fr->inner, fr->xr, fr->yr));
  else PetscCall(PCApply(fr->inner, fr->xr, fr->yr));
  PetscCall(MatMult(fr->R, fr->yr, y));
  PetscFunctionReturn(0);
}

static PetscErrorCode PCApply_FpFrame(PC pc, Vec x, Vec y) { return FpFrameApply(pc, x, y, PETSC_FALSE); }

static PetscErrorCode PCApplyTranspose_FpFrame(PC pc, Vec x, Vec y) { return FpFrameApply(pc, x, y, PETSC_TRUE); }

static PetscErrorCode PCView_FpFrame(PC pc, PetscViewer viewer)
{
  PC_FpFrame *fr = (PC_FpFrame *)pc->data;
  PetscBool   ascii;

  PetscFunctionBegin;
  PetscCall(PetscObjectTypeCompare((PetscObject)viewer, PETSCVIEWERASCII, &ascii));
  if (ascii) {
    PetscCall(PetscViewerASCIIPrintf(viewer, "  R P(R^T A R) R^T, R: displacements of fracture node copies in their fracture's (t, n) frame\n"));
    if (fr->inner) {
      PetscCall(PetscViewerASCIIPushTab(viewer));
      PetscCall(PCView(fr->inner, viewer));
      PetscCall(PetscViewerASCIIPopTab(viewer));
    }
  }
  PetscFunctionReturn(0);
}

static PetscErrorCode PCCreate_FpFrame(PC pc)
{
  PC_FpFrame *fr;

  PetscFunctionBegin;
  PetscCall(PetscNew(&fr));
  pc->data                 = (void *)fr;
  pc->ops->setup           = PCSetUp_FpFrame;
  pc->ops->apply           = PCApply_FpFrame;
  pc->ops->applytranspose  = PCApplyTranspose_FpFrame;
  pc->ops->reset           = PCReset_FpFrame;
  pc->ops->destroy         = PCDestroy_FpFrame;
  pc->ops->view            = PCView_FpFrame;
  pc->ops->setfromoptions  = NULL;
  PetscFunctionReturn(0);
}

PetscErrorCode fp_frame_register(void) { return PCRegister("fpframe", PCCreate_FpFrame); }
