// Whole-body calibration (Sections 3-4) of the synthetic performer from a 2,000-frame ROM trial
// (120 Hz, 0.2 mm noise, 5 % burst occlusion). Target: under 5 s on the 2-core machine.
#include <cstdio>

#include <benchmark/benchmark.h>

#include "core/calibration/calibrate.h"
#include "core/model/reference_pose.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

void BM_CalibrateWholeBody2000Frames(benchmark::State& state) {
  const KinematicModel db = KinematicModel::Db();
  const PerformerModel truth = MakeSyntheticPerformer(db);
  SyntheticTrialOptions zo;
  zo.motion = SyntheticMotion::kZero;
  zo.seconds = 3.0;
  SyntheticTrial zero = MakeSyntheticTrial(truth, zo);
  SyntheticTrialOptions ro;
  ro.motion = SyntheticMotion::kRom;
  ro.seconds = 2000 / 120.0;
  ro.seed = 3;
  SyntheticTrial rom = MakeSyntheticTrial(truth, ro);
  OcclusionConfig oc;
  oc.fraction = 0.05;
  oc.mean_burst = 12.0;
  AddMeasurementErrors(zero.markers, 0.0002, oc, 1);
  AddMeasurementErrors(rom.markers, 0.0002, oc, 2);
  const LabelledMarkers lm = LabelsFromModel(truth, rom.markers, "LSHO", "RSHO");
  CalibrationOptions o;
  o.axes.num_threads = static_cast<int>(state.range(0));
  PerformerModel model;
  for (auto _ : state) {
    model = Calibrate(db, zero.markers, lm, rom.markers, lm, o);
    benchmark::DoNotOptimize(model.markers.data());
  }
  state.counters["frames"] = rom.markers.num_frames();
  for (const auto& [name, c] : model.chains) state.counters["iter_" + name] = c.iterations;
}
BENCHMARK(BM_CalibrateWholeBody2000Frames)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace mimic

BENCHMARK_MAIN();
