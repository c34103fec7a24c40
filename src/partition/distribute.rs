//! The partition of a run (collective): METIS on rank 0, overlapping other set-up work, then
//! broadcast to every rank.

use super::{metis_cells, Partition};
use crate::error::{collective, AppError};
use crate::mesh::Mesh;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::time::Instant;

/// The cell partition of `mesh` over the ranks of `world`, with `work` done meanwhile on every
/// rank. METIS runs on rank 0 in a thread while every rank does `work` (the scene, which does not
/// depend on the partition): on 2 ranks at 1M triangles this hides about 0.5 s of the 0.8 s rank
/// 0 spends partitioning. Returns the partition, `work`'s result and the seconds not hidden
/// (waiting for METIS, the broadcast, the ownership). Collective, errors included.
pub fn distribute<T>(
    world: &SimpleCommunicator,
    mesh: &Mesh,
    work: impl FnOnce() -> T,
) -> Result<(Partition, T, f64), AppError> {
    let rank = world.rank() as usize;
    let nranks = world.size() as usize;
    if mesh.num_cells() < nranks {
        return Err(AppError::Input(format!(
            "the mesh has {} triangles, fewer than the {nranks} MPI ranks; refine the mesh or use fewer ranks",
            mesh.num_cells()
        )));
    }
    let (owner, done, t0) = std::thread::scope(|sc| {
        let metis = (rank == 0 && nranks > 1).then(|| sc.spawn(|| metis_cells(mesh, nranks)));
        let done = work();
        let t0 = Instant::now();
        let owner = match metis {
            Some(h) => h
                .join()
                .unwrap_or_else(|_| Err("the METIS partitioning thread panicked".into())),
            None if rank == 0 => metis_cells(mesh, nranks),
            None => Ok(vec![0u32; mesh.num_cells()]),
        };
        (owner, done, t0)
    });
    if nranks > 1 {
        barrier_sleeping(world);
    }
    // METIS fails on rank 0 alone (too few cells for the ranks): every rank stops.
    let mut owner = collective(world, "partition", owner.map_err(AppError::Run))?;
    world.process_at_rank(0).broadcast_into(&mut owner[..]);
    let part = Partition::from_cell_owner(mesh, nranks, owner);
    Ok((part, done, t0.elapsed().as_secs_f64()))
}

/// A barrier at which the ranks that arrive early sleep between polls instead of spinning in MPI
/// (Open MPI busy-waits in a blocking call). On 2 ranks and 2 cores, rank 1 waiting for rank 0's
/// METIS partition would otherwise keep the core that rank 0's METIS thread and scene need.
fn barrier_sleeping(world: &SimpleCommunicator) {
    let mut req = world.immediate_barrier();
    loop {
        match req.test() {
            Ok(_) => return,
            Err(r) => {
                req = r;
                std::thread::sleep(std::time::Duration::from_micros(200));
            }
        }
    }
}
