//! Build script: finds the installed PETSc (Debian's by default), checks that it is built for real
//! double scalars and 32-bit indices, generates FFI bindings with bindgen and compiles the C shim.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};

const DEBIAN_PETSC_DIR: &str = "/usr/lib/petscdir/petsc3.18/x86_64-linux-gnu-real";

fn fail(msg: &str) -> ! {
    eprintln!("\nerror: fracporo build: {msg}\n");
    panic!("fracporo build: {msg}");
}

fn main() {
    println!("cargo:rerun-if-changed=src/petsc/c/wrapper.h");
    println!("cargo:rerun-if-changed=src/petsc/c/shim.h");
    println!("cargo:rerun-if-changed=src/petsc/c/shim.c");
    println!("cargo:rerun-if-changed=src/petsc/c/frame_pc.c");
    println!("cargo:rerun-if-changed=src/petsc/c/sa_pc.c");
    println!("cargo:rerun-if-env-changed=PETSC_DIR");
    println!("cargo:rerun-if-env-changed=PETSC_ARCH");

    let petsc_dir = env::var("PETSC_DIR").unwrap_or_else(|_| DEBIAN_PETSC_DIR.to_string());
    let petsc_dir = PathBuf::from(petsc_dir);
    let arch_dir = match env::var("PETSC_ARCH") {
        Ok(a) if !a.is_empty() => petsc_dir.join(a),
        _ => petsc_dir.clone(),
    };
    let pc_dir = arch_dir.join("lib/pkgconfig");
    let old = env::var("PKG_CONFIG_PATH").unwrap_or_default();
    let new_path = if old.is_empty() {
        pc_dir.display().to_string()
    } else {
        format!("{}:{old}", pc_dir.display())
    };
    // SAFETY-free: build scripts are single-threaded; set_var only affects pkg-config below.
    env::set_var("PKG_CONFIG_PATH", &new_path);

    let petsc = pkg_config::Config::new()
        .atleast_version("3.18")
        .probe("PETSc")
        .unwrap_or_else(|e| {
            fail(&format!(
                "PETSc not found via pkg-config (looked in {} and the default paths): {e}.\n  \
                 Install it with `apt-get install petsc-dev` (Debian 12), or set PETSC_DIR (and PETSC_ARCH) \
                 to a PETSc installation built with real double scalars and 32-bit indices.",
                pc_dir.display()
            ))
        });

    // Check the configuration of the PETSc we found.
    let conf = petsc
        .include_paths
        .iter()
        .map(|p| p.join("petscconf.h"))
        .find(|p| p.exists())
        .unwrap_or_else(|| fail("petscconf.h not found in PETSc's include paths"));
    let conf_text = fs::read_to_string(&conf)
        .unwrap_or_else(|e| fail(&format!("cannot read {}: {e}", conf.display())));
    let defined = |name: &str| {
        conf_text
            .lines()
            .any(|l| l.trim_start().starts_with(&format!("#define {name} ")))
    };
    if defined("PETSC_USE_COMPLEX") {
        fail(&format!(
            "the PETSc at {} is built for complex scalars; fracporo needs real scalars \
             (Debian: use PETSC_DIR={DEBIAN_PETSC_DIR})",
            conf.display()
        ));
    }
    if defined("PETSC_USE_64BIT_INDICES") {
        fail(&format!(
            "the PETSc at {} uses 64-bit indices; fracporo is built for 32-bit PetscInt",
            conf.display()
        ));
    }
    if !defined("PETSC_USE_REAL_DOUBLE") {
        fail(&format!(
            "the PETSc at {} is not built for double precision",
            conf.display()
        ));
    }
    for pkg in ["PETSC_HAVE_HYPRE", "PETSC_HAVE_MUMPS"] {
        if !defined(pkg) {
            println!(
                "cargo:warning=PETSc at {} lacks {pkg}; the default solver recipes need it",
                petsc_dir.display()
            );
        }
    }

    // MPI include paths (PETSc.pc does not carry them).
    let mpi = pkg_config::Config::new()
        .cargo_metadata(false)
        .probe("ompi-c")
        .unwrap_or_else(|e| {
            fail(&format!(
                "Open MPI not found via pkg-config `ompi-c`: {e}; install libopenmpi-dev"
            ))
        });

    let mut includes: Vec<PathBuf> = petsc.include_paths.clone();
    includes.extend(mpi.include_paths.iter().cloned());
    includes.push(PathBuf::from("src/petsc/c"));

    // C shim.
    let mut build = cc::Build::new();
    build
        .file("src/petsc/c/shim.c")
        .file("src/petsc/c/frame_pc.c")
        .file("src/petsc/c/sa_pc.c")
        .warnings(true);
    for i in &includes {
        build.include(i);
    }
    build.compile("fracporo_shim");

    // Bindings.
    let mut builder = bindgen::Builder::default()
        .header("src/petsc/c/wrapper.h")
        .allowlist_function("^(Petsc|Vec|Mat|KSP|PC|SNES|IS|ISLocalToGlobalMapping|fp_)[A-Za-z_]*")
        .allowlist_type("^(Petsc|Vec|Mat|KSP|PC|SNES|IS|_p_)[A-Za-z_]*")
        .allowlist_var("^(PETSC|MAT|VEC|KSP|PC|SNES|NORM|INSERT|ADD|SCATTER)_[A-Za-z_0-9]*")
        .allowlist_var("^(MATMPIAIJ|MATAIJ|MATBAIJ|MATMPIBAIJ|PCFIELDSPLIT|PCHYPRE|PCLU|PCBJACOBI|KSPGMRES|KSPCG|SNESNEWTONLS|SNESKSPONLY)")
        .blocklist_type("^(MPI_Comm|ompi_communicator_t)$")
        .raw_line("pub use mpi::ffi::MPI_Comm;")
        .prepend_enum_name(false)
        .derive_default(false)
        .layout_tests(false)
        .generate_comments(false)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));
    for i in &includes {
        builder = builder.clang_arg(format!("-I{}", i.display()));
    }
    let bindings = builder.generate().unwrap_or_else(|e| {
        fail(&format!(
            "bindgen failed on PETSc headers: {e}; is libclang-dev installed?"
        ))
    });
    let out = PathBuf::from(env::var("OUT_DIR").unwrap()).join("petsc_bindings.rs");
    bindings
        .write_to_file(&out)
        .unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", out.display())));
    let _ = Path::new(&out);
}
