#pragma once
// hybridsim as a library, in one include: describe a loop (LoopSpec: make_builtin_loop,
// read_loop_file with the file's own settings, LoopSettings to override them), prepare it
// (its operating point, linearisation and theory), run it on either clock with any
// FrameSink (LoopRun), judge the run against the theory (RunVerdict), and write what it
// made (CsvFrameWriter, FrameTable, the study documents). docs/library.md has a program.
//
//   #include <hybridsim/hybridsim.hpp>
//   const hybridsim::LoopSpec spec = hybridsim::read_loop_file("loop.json");
//   const hybridsim::PreparedLoop p = hybridsim::prepare(spec);   // operating point, theory
//   hybridsim::LoopRun run(p);
//   const hybridsim::RunVerdict v = run.judge(run.run(nullptr));  // v.measured vs p.theory
//
// Every public header of the library layers (src/layers.txt, the hybridsim::hybridsim
// target) but three, which a program includes by name when it needs them:
//   hybridsim/analog/exact_integrator.hpp   the exact integrator's class, internal;
//   hybridsim/telemetry/lcm_publisher.hpp   LCM telemetry of a run, and
//   hybridsim/telemetry/lcm_log.hpp         reading an LCM log back: both hold JSON
//                                           documents (the whole <nlohmann/json.hpp>),
//                                           lcm_log.hpp the generated LCM types too.
// The headers name nlohmann::json through <nlohmann/json_fwd.hpp> only: a program that
// reads or writes the JSON the *_json() functions return includes <nlohmann/json.hpp>
// itself. Eigen is <Eigen/Core> (the patch matrices of LoopSpec, TheoryResult); the
// decompositions and the matrix exponential stay inside the library.
//
// The headers need C++20.

// fmi: an FMU (FMI 2.0 / 3.0 Model Exchange) as the analog plant.
#include "hybridsim/fmi/fmu_instance.hpp"
#include "hybridsim/fmi/fmu_model.hpp"

// spec: the loop description, loop files, tables, units, errors.
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/choice_names.hpp"
#include "hybridsim/spec/equations.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/frame_bounds.hpp"
#include "hybridsim/spec/frame_schedule.hpp"
#include "hybridsim/spec/input_file.hpp"
#include "hybridsim/spec/json_keys.hpp"
#include "hybridsim/spec/linearise.hpp"
#include "hybridsim/spec/loop_digest.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/loop_settings.hpp"
#include "hybridsim/spec/loop_spec.hpp"
#include "hybridsim/spec/table.hpp"
#include "hybridsim/spec/table_io.hpp"
#include "hybridsim/spec/table_lookup.hpp"
#include "hybridsim/spec/units.hpp"

// analog and digital: the two halves of the loop.
#include "hybridsim/analog/analog_model.hpp"
#include "hybridsim/analog/integrator.hpp"
#include "hybridsim/digital/converters.hpp"
#include "hybridsim/digital/digital_computer.hpp"

// emulator: runs a LoopSpec frame by frame.
#include "hybridsim/emulator/clock.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/emulator/frame_plan.hpp"
#include "hybridsim/emulator/frame_timing.hpp"

// theory: the Z-transform theory and the paper's closed forms.
#include "hybridsim/theory/closed_forms.hpp"
#include "hybridsim/theory/paper_reference.hpp"
#include "hybridsim/theory/theory.hpp"

// analysis: measurement of a run, frame-rate requirements, sweeps.
#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/analysis/loop_frame_rate.hpp"
#include "hybridsim/analysis/loop_modes.hpp"
#include "hybridsim/analysis/loop_sweep.hpp"
#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/analysis/mode_fit.hpp"
#include "hybridsim/analysis/sweep.hpp"

// realtime: runs on the wall clock, hardware in the loop's plant side.
#include "hybridsim/realtime/clock_ns.hpp"
#include "hybridsim/realtime/plant_runner.hpp"
#include "hybridsim/realtime/realtime_runner.hpp"
#include "hybridsim/realtime/rt_thread_mark.hpp"
#include "hybridsim/realtime/timing_stats.hpp"

// telemetry: CSV, the run summary, the frame layout and LCM URLs.
#include "hybridsim/telemetry/csv_writer.hpp"
#include "hybridsim/telemetry/frame_layout.hpp"
#include "hybridsim/telemetry/frame_queue.hpp"
#include "hybridsim/telemetry/frame_table.hpp"
#include "hybridsim/telemetry/lcm_url.hpp"
#include "hybridsim/telemetry/pending_file.hpp"
#include "hybridsim/telemetry/report.hpp"

// hil: the hardware-in-the-loop link over LCM.
#include "hybridsim/study/loop_run.hpp"
#include "hybridsim/study/prepared_loop.hpp"
#include "hybridsim/study/study_report.hpp"
#include "hybridsim/hil/lcm_link.hpp"
