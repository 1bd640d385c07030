// Fit time and memory of the wrinkle model on a large map: a synthetic training set (random
// compressions, normals from random per-texel polynomials) of SIZE² texels and POSES poses, fitted
// with each given {L,M,N}, pooling window and thread count, as the report fits it (per texel, unguarded)
// and guarded and calibrated (the default: strain boxes, left-out fits per pose); prints a Markdown
// table with the peak resident memory (getrusage). Figures in docs/PERFORMANCE.md.
//
//   facewarp_wrinkle_fit [SIZE=2048] [POSES=16]
#include <sys/resource.h>

#include <chrono>
#include <cstdlib>
#include <random>
#include <thread>

#include <fmt/format.h>

#include "geometry/wrinkle_model.h"

using namespace facewarp;

namespace {

long peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024;
}

}  // namespace

int main(int argc, char** argv) {
  const int size = argc > 1 ? std::atoi(argv[1]) : 2048, poses = argc > 2 ? std::atoi(argv[2]) : 16;
  if (size < 8 || poses < 1) {
    fmt::print(stderr, "usage: facewarp_wrinkle_fit [SIZE] [POSES]\n");
    return 2;
  }
  const long before = peak_rss_mb();
  WrinkleTrainingSet data(size, size, poses);
  std::mt19937 random(1);
  std::uniform_real_distribution<float> strain(-0.3f, 0.0f), coefficient(-0.5f, 0.5f);
  for (size_t texel = 0; texel < data.texels(); ++texel) {
    const float a = coefficient(random), b = coefficient(random), c = coefficient(random);
    for (int pose = 0; pose < poses; ++pose) {
      TextureStrain e{strain(random), strain(random), strain(random)};
      data.set(texel, pose, e, {a * e.ss + b * e.tt * e.tt, c * e.st + a * e.ss * e.ss * e.ss});
    }
  }
  const size_t bytes = (data.strain.size() + data.normal.size()) * sizeof(float) + data.mask.size();
  fmt::print("training set {}² texels × {} poses: {:.0f} MiB (peak RSS {} MiB, {} MiB before)\n\n", size, poses,
             static_cast<double>(bytes) / (1 << 20), peak_rss_mb(), before);
  fmt::print(
      "| model | degrees {{L,M,N}} | window | threads | fit (s) | texels/s | coefficients (MiB) | peak RSS (MiB) |\n");
  fmt::print("|---|---|---|---|---|---|---|---|\n");
  const int hardware = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // The report's per-texel fit (unguarded), then the guarded and calibrated default.
  struct Case {
    WrinkleDegrees degrees;
    int window, threads;
    bool guarded;
  };
  std::vector<Case> cases = {{{1, 1, 1}, 0, 1, false},        {{1, 1, 1}, 0, hardware, false},
                             {{3, 3, 3}, 0, 1, false},        {{3, 3, 3}, 0, hardware, false},
                             {{1, 1, 1}, 1, hardware, false}, {{1, 1, 1}, 0, hardware, true},
                             {{1, 1, 1}, 2, hardware, true}};
  for (const auto& c : cases) {
    WrinkleFitOptions options;
    options.degrees = c.degrees;
    options.window = c.window;
    options.threads = c.threads;
    options.fade = c.guarded ? 1.0 : 0.0;
    auto start = std::chrono::steady_clock::now();
    WrinkleModel model = fit_wrinkle_model(data, options);
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    fmt::print("| {} | {{{},{},{}}} | {} | {} | {:.2f} | {:.2e} | {:.0f} | {} |\n",
               c.guarded ? "guarded, calibrated" : "report's", c.degrees.ss, c.degrees.tt, c.degrees.st, c.window,
               c.threads, seconds, static_cast<double>(data.texels()) / seconds,
               static_cast<double>(model.coefficients.size() * sizeof(float)) / (1 << 20), peak_rss_mb());
  }
  return 0;
}
