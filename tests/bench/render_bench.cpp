// Off-screen rendering speed: ms per 800 × 600 frame of the FANUC arm after warm-up (context
// made, shaders compiled, framebuffers and meshes uploaded), with and without PNG encoding, and
// the cost of a new Renderer with its first frame. Wall-clock time: llvmpipe rasterises on
// worker threads. Run: build/tests/appell_render_bench
#include <benchmark/benchmark.h>

#include "model/catalog.hpp"
#include "render/offscreen.hpp"
#include "render/png.hpp"
#include "render/scene.hpp"

namespace {

using namespace appell;

struct Fanuc {
  model::ModelCatalog catalog{APPELL_SOURCE_DIR "/models"};
  std::shared_ptr<const engine::Model> model = catalog.model("fanuc_lrmate200ic5h");
  std::vector<render::PreparedVisual> visuals = render::prepareVisuals(*catalog.visuals("fanuc_lrmate200ic5h"));
};

const Fanuc& fanuc() {
  static const Fanuc instance;
  return instance;
}

// A pose that changes every frame (joint 3 sweeping), as in a trajectory.
render::Scene sceneAt(long frame) {
  Eigen::VectorXd q(5);
  q << 0.3, 0.4, 0.01 * static_cast<double>(frame % 314), -0.5, 0.2;
  return render::buildScene(*fanuc().model, fanuc().visuals, q);
}

void BM_RenderFanuc800x600(benchmark::State& state) {
  static render::Renderer renderer;
  benchmark::DoNotOptimize(renderer.render(sceneAt(0), 800, 600));  // warm-up
  long frame = 0;
  for (auto _ : state) benchmark::DoNotOptimize(renderer.render(sceneAt(++frame), 800, 600));
}
BENCHMARK(BM_RenderFanuc800x600)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderFanuc800x600Png(benchmark::State& state) {
  static render::Renderer renderer;
  benchmark::DoNotOptimize(renderer.render(sceneAt(0), 800, 600));
  long frame = 0;
  for (auto _ : state) benchmark::DoNotOptimize(render::encodePng(renderer.render(sceneAt(++frame), 800, 600)));
}
BENCHMARK(BM_RenderFanuc800x600Png)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderFanuc400x300(benchmark::State& state) {
  static render::Renderer renderer;
  benchmark::DoNotOptimize(renderer.render(sceneAt(0), 400, 300));
  long frame = 0;
  for (auto _ : state) benchmark::DoNotOptimize(renderer.render(sceneAt(++frame), 400, 300));
}
BENCHMARK(BM_RenderFanuc400x300)->Unit(benchmark::kMillisecond)->UseRealTime();

// A new context with its shaders compiled, no frame.
void BM_NewRenderer(benchmark::State& state) {
  for (auto _ : state) render::Renderer renderer;
}
BENCHMARK(BM_NewRenderer)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);

// A new context, shader compilation, framebuffers and uploads, and the first 800 × 600 frame.
void BM_NewRendererAndFirstFrame(benchmark::State& state) {
  const render::Scene scene = sceneAt(0);
  for (auto _ : state) {
    render::Renderer renderer;
    benchmark::DoNotOptimize(renderer.render(scene, 800, 600));
  }
}
BENCHMARK(BM_NewRendererAndFirstFrame)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
