// PIV speed: correlation windows per second per core for 32/64/128 px windows (FFT) against the direct
// correlation baseline, and a whole 1024 x 1024 pair with 1 and 2 OpenMP threads.
#include <benchmark/benchmark.h>

#include "mlfb/piv/conv_fit.hpp"
#include "mlfb/piv/correlate.hpp"
#include "mlfb/piv/synth.hpp"

using namespace mlfb::piv;

namespace {

struct WindowData {
  std::vector<double> a, b;
};

WindowData make_window(int n) {
  SynthSettings s;
  s.width = s.height = n;
  s.window = n;
  s.diameter = 4.0;
  s.density = 20.0;
  s.dx = 1.3;
  s.dy = 0.4;
  const SynthPair p = generate_pair(s);
  WindowData w{std::vector<double>(std::size_t(n) * n), std::vector<double>(std::size_t(n) * n)};
  // Intensity normalisation as in analyse_pair: subtract each window's mean (eq. 2.3).
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < w.a.size(); ++i) {
    ma += double(p.a.pixels[i]);
    mb += double(p.b.pixels[i]);
  }
  ma /= double(w.a.size());
  mb /= double(w.b.size());
  for (std::size_t i = 0; i < w.a.size(); ++i) {
    w.a[i] = double(p.a.pixels[i]) - ma;
    w.b[i] = double(p.b.pixels[i]) - mb;
  }
  return w;
}

// The three least-squares peak fits of one window (cross-correlation, both autocorrelations).
void fit_three_peaks(const Correlator::Planes& p) {
  benchmark::DoNotOptimize(
      fit_peak(p.cross, p.usable_cross, p.half, PeakFit::kLeastSquares, 0.5, true, true));
  benchmark::DoNotOptimize(fit_peak(p.auto_a, p.usable_a, p.half, PeakFit::kLeastSquares, 0.5, false, true));
  benchmark::DoNotOptimize(fit_peak(p.auto_b, p.usable_b, p.half, PeakFit::kLeastSquares, 0.5, false, true));
}

// One window: 2 forward + 3 inverse FFTs (cross and both autocorrelations), bias correction, 3 peak fits.
void BM_WindowFFT(benchmark::State& st) {
  const int n = int(st.range(0));
  const WindowData w = make_window(n);
  const Correlator c(n, true);
  auto ws = c.workspace();
  Correlator::Planes p;
  for (auto _ : st) {
    c.correlate(*ws, w.a, w.b, nullptr, nullptr, true, 0.25, p);
    fit_three_peaks(p);
  }
  st.counters["windows_per_s"] = benchmark::Counter(double(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WindowFFT)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMicrosecond);

// One window with the search-area correlation (window of A against B enlarged by N/2; 4 forward + 3
// inverse FFTs) and the same fits: the cost of no loss of pairs against BM_WindowFFT.
void BM_WindowSearchArea(benchmark::State& st) {
  const int n = int(st.range(0));
  const WindowData w = make_window(2 * n);
  // The window is the centre of the 2n x 2n image; the area is the whole image.
  std::vector<double> wa(std::size_t(n) * n), wb(wa.size());
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      wa[std::size_t(y) * n + x] = w.a[std::size_t(y + n / 2) * 2 * n + std::size_t(x + n / 2)];
      wb[std::size_t(y) * n + x] = w.b[std::size_t(y + n / 2) * 2 * n + std::size_t(x + n / 2)];
    }
  const Correlator c(n, true);
  auto ws = c.workspace();
  Correlator::WindowInput in;
  in.a = wa.data();
  in.b = wb.data();
  in.area_a = w.a.data();
  in.area_b = w.b.data();
  Correlator::RawPlanes raw;
  Correlator::Planes p;
  for (auto _ : st) {
    c.correlate_raw(*ws, in, raw);
    finish_planes(raw, true, 0.25, p);
    fit_three_peaks(p);
  }
  st.counters["windows_per_s"] = benchmark::Counter(double(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WindowSearchArea)->Arg(32)->Arg(64)->Unit(benchmark::kMicrosecond);

// The convolution fit of one window's planes (after BM_WindowFFT's work), started from the peak fits.
void BM_ConvFit(benchmark::State& st) {
  const int n = int(st.range(0));
  const WindowData w = make_window(n);
  const Correlator c(n, true);
  auto ws = c.workspace();
  Correlator::Planes p;
  c.correlate(*ws, w.a, w.b, nullptr, nullptr, true, 0.25, p);
  const PeakFitResult pc =
      fit_peak(p.cross, p.usable_cross, p.half, PeakFit::kLeastSquares, 0.5, true, true, &p.overlap_cross);
  const PeakFitResult pa = fit_peak(p.auto_a, p.usable_a, p.half, PeakFit::kLeastSquares, 0.5, false, true);
  const ConvolutionFit fitter(p.half);
  auto cws = fitter.workspace();
  ConvFitStart start;
  start.xc = pc.xc;
  start.yc = pc.yc;
  start.sx2 = pc.sx2 - pa.sx2;
  start.sy2 = pc.sy2 - pa.sy2;
  start.sac_x2 = pa.sx2;
  start.sac_y2 = pa.sy2;
  int evaluations = 0;
  for (auto _ : st) {
    const ConvFitResult r = fitter.fit(*cws, p.cross, p.usable_cross, p.auto_a, p.usable_a, start);
    evaluations = r.evaluations;
    benchmark::DoNotOptimize(r);
  }
  st.counters["model_evaluations"] = evaluations;
  st.counters["windows_per_s"] = benchmark::Counter(double(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ConvFit)->Arg(32)->Arg(64)->Unit(benchmark::kMicrosecond);

// Baseline: the same planes by the direct sum of eq. 2.3 (shifts up to N/2), and the same fits.
void BM_WindowDirect(benchmark::State& st) {
  const int n = int(st.range(0));
  const WindowData w = make_window(n);
  Correlator::Planes p;
  for (auto _ : st) {
    correlate_direct(w.a, w.b, n, true, 0.25, p);
    fit_three_peaks(p);
  }
  st.counters["windows_per_s"] = benchmark::Counter(double(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WindowDirect)->Arg(32)->Unit(benchmark::kMicrosecond);

// A whole 1024 x 1024 pair, 32 px windows, 50% overlap (3969 windows), background masking on.
void BM_Pair1024(benchmark::State& st) {
  SynthSettings s;
  s.width = s.height = 1024;
  s.window = 32;
  s.diameter = 4.0;
  s.density = 20.0;
  s.dx = 1.3;
  s.dy = 0.4;
  const SynthPair p = generate_pair(s);
  PivSettings ps;
  ps.window = 32;
  ps.overlap = 0.5;
  ps.dt = 1;
  ps.magnification = 1;
  ps.threads = int(st.range(0));
  ps.theta = st.range(1) != 0 ? ThetaMethod::kConvolution : ThetaMethod::kWidth;
  long windows = 0;
  for (auto _ : st) {
    const PivField f = analyse_pair(p.a, p.b, ps);
    windows += long(f.windows.size());
  }
  st.counters["windows_per_s"] = benchmark::Counter(double(windows), benchmark::Counter::kIsRate);
}
// Args: threads, theta method (0: width, eqs. 2.12-2.13, the baseline; 1: convolution fit).
BENCHMARK(BM_Pair1024)
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Ensemble correlation: K pairs of 512 x 512 px, 64 px windows, 50% overlap (225 windows), convolution fit,
// 1 thread. The planes of the K pairs are summed and fitted once, so the cost per pair falls towards the
// correlation cost as K grows; counter pairs_per_s against K = 1 (the single-pair analysis).
void BM_Ensemble512(benchmark::State& st) {
  const int k = int(st.range(0));
  std::vector<SynthPair> pairs;
  for (int e = 0; e < k; ++e) {
    SynthSettings s;
    s.width = s.height = 512;
    s.window = 64;
    s.diameter = 4.0;
    s.density = 20.0;
    s.gaussian = true;
    s.sigma_x = 1.0;
    s.sigma_y = 2.0;
    s.seed = std::uint64_t(1 + e);
    pairs.push_back(generate_pair(s));
  }
  std::vector<FramePairRef> refs;
  for (const SynthPair& p : pairs) refs.push_back({&p.a, &p.b});
  PivSettings ps;
  ps.window = 64;
  ps.overlap = 0.5;
  ps.dt = 1;
  ps.magnification = 1;
  ps.threads = 1;
  for (auto _ : st) benchmark::DoNotOptimize(analyse_ensemble(refs, ps));
  st.counters["pairs_per_s"] = benchmark::Counter(double(st.iterations()) * k, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Ensemble512)->Arg(1)->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
