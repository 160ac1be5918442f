// Level 2 of the simulation job (runtime::run_sim_job, tandem/runtime/sim_job.hpp): the MuJoCo planar
// walker (walker.hpp) follows a recorded trial of both legs with the job's controller stack on the
// prosthetic knee, and writes the run directory. Part of tandem::sim_mujoco (build tree only): a
// program or module built with it calls register_walker_job() once, and `level 2` jobs then run here.
#pragma once

#include "tandem/runtime/sim_job.hpp"

namespace tandem::sim {

/// The level-2 job: `resolved` as run_sim_job checked it. Throws io::OptionError for a scenario that
/// is not a recorded trial, faults (the walker has no fault injector) or a control period that is not
/// a multiple of the 1 ms physics step.
runtime::SimJobResult run_walker_job(const runtime::SimJob& job, const runtime::ResolvedSimJob& resolved);

/// Registers run_walker_job as the level-2 job of run_sim_job (runtime::set_level2_job).
void register_walker_job();

}  // namespace tandem::sim
