//! Which solver a scene gets: the built-in recipe (`petsc-options/*.opts`, applied as option
//! defaults so that the user's options win), Newton's defaults for nonlinear physics, and the
//! reuse of the displacement preconditioner. A new recipe is a file in `petsc-options/`, named in
//! [`super::recipe`] and chosen in [`default_recipe`].

use crate::error::{AppError, Reporter};
use crate::petsc::Options;
use crate::system::System;

/// What [`configure`] chose for a scene.
pub struct Choice {
    /// The built-in recipe (a name of [`super::recipe`]).
    pub recipe: &'static str,
    /// The scene is nonlinear (contact or the cubic law from the opening): Newton.
    pub nonlinear: bool,
    /// The band of PC type fpframe ([`super::frame::configure`]).
    pub frame_band: usize,
}

/// Puts the solver choices of the scene of `system` into the options database, as defaults.
pub fn configure(system: &System, rep: &Reporter) -> Result<Choice, AppError> {
    let (mech_on, flow_on) = (system.dofs.fields.displacement, system.dofs.fields.pressure);
    let contact = system.has_contact();
    let nonlinear = contact
        || system.fmech.as_ref().is_some_and(|fm| {
            fm.coupling
                .as_ref()
                .is_some_and(|c| c.cubic.iter().any(|&b| b))
        });
    let fracture_sa =
        mech_on && system.fmech.is_some() && super::sa::enabled().map_err(AppError::Input)?;
    let recipe = default_recipe(mech_on, flow_on, fracture_sa);
    if nonlinear {
        newton_defaults(contact, rep)?;
    }
    let frame_band = super::frame::configure(mech_on && flow_on && system.fmech.is_some())
        .map_err(AppError::Input)?;
    super::apply_recipe(recipe).map_err(AppError::Run)?;
    keep_u_preconditioner(system.displacement_rows_constant()).map_err(AppError::Run)?;
    Ok(Choice {
        recipe,
        nonlinear,
        frame_band,
    })
}

/// Nonlinear physics (cubic law from the opening, contact): Newton with a backtracking line
/// search instead of the recipes' single linear solve; the user's options still win.
fn newton_defaults(contact: bool, rep: &Reporter) -> Result<(), AppError> {
    if contact {
        // Penalty contact switches its active set between iterations; the backtracking search
        // then takes ever shorter steps (measured: 25 iterations, residual / 2.6, on
        // cases/stress/contact-compressed.toml), while full steps converge in 3 to 4.
        Options::set_default("-snes_linesearch_type", "basic")
            .map_err(|e| AppError::Run(e.to_string()))?;
    }
    Options::apply_defaults_text(NEWTON_DEFAULTS).map_err(|e| AppError::Run(e.to_string()))?;
    // Every recipe file says `-snes_type ksponly` (one linear solve: right for linear scenes).
    // Given with `-options_file`, it would win over the defaults above and a nonlinear step
    // would end after one linear solve, unconverged but reported as converged.
    let ksponly = Options::get_string("-snes_type").map_err(|e| AppError::Run(e.to_string()))?;
    if ksponly.as_deref() == Some("ksponly") {
        Options::set("-snes_type", "newtonls").map_err(|e| AppError::Run(e.to_string()))?;
        rep.say("note: the scene is nonlinear (contact or cubic law): `-snes_type ksponly` from the options is replaced by `newtonls` (Newton), since one linear solve would not converge a step");
    }
    Ok(())
}

/// SNES defaults of scenes with nonlinear physics (applied before the recipe, as defaults).
const NEWTON_DEFAULTS: &str = "-snes_type newtonls
-snes_linesearch_type bt
-snes_rtol 1e-8
-snes_atol 1e-50
-snes_stol 1e-14
-snes_max_it 25
";

/// The built-in recipe of a scene; `fracture_sa`: the scene has split-node fractures and mechanics,
/// and `-fp_fracture_sa` is not 0 (fracture-aware smoothed aggregation on the displacements).
pub fn default_recipe(mech: bool, flow: bool, fracture_sa: bool) -> &'static str {
    match (mech, flow, fracture_sa) {
        (true, false, false) => "mechanics-amg",
        (true, false, true) => "mechanics-sa",
        (false, true, _) => "flow-default",
        (_, _, false) => "poro-fieldsplit",
        (_, _, true) => "poro-fieldsplit-sa",
    }
}

/// Option that keeps the preconditioner of the "u" split once it is set up.
pub const KEEP_U_PC: &str = "-fieldsplit_u_ksp_reuse_preconditioner";

/// In a coupled scene without contact (`constant_uu`,
/// [`crate::system::System::displacement_rows_constant`]) solved by a field split, the "u"
/// split's preconditioner is set up once for the run ([`KEEP_U_PC`] as a default; `KEEP_U_PC 0`
/// sets it up again with every Jacobian). Its matrix, the u-u block, is the same at every step
/// length and in every state, and so are the displacement rows the assembly keeps
/// (`solver::direct`, `FpFlowRows`). A step-length change, or a Newton iteration of a cubic-law
/// scene, then rebuilds the pressure side alone (the fixed-stress matrix and its AMG), not the
/// aggregation or AMG hierarchy of the displacements (docs/performance.md, "The displacement
/// preconditioner set up once").
fn keep_u_preconditioner(constant_uu: bool) -> Result<(), String> {
    let fieldsplit = Options::get_string("-pc_type")
        .map_err(|e| e.to_string())?
        .is_some_and(|t| t == "fieldsplit");
    if constant_uu && fieldsplit {
        Options::set_default(KEEP_U_PC, "1").map_err(|e| e.to_string())?;
    }
    Ok(())
}
