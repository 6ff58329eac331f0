// `ijpf bench filter`: timed as in the paper (section IV-E): from before the initial particles
// are generated until the last iteration, on precalculated actuator moves and POM changes,
// repeated; the frequency is iterations / runtime, averaged over the repeats.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.h"
#include "ijpf/filter/online.h"
#include "ijpf/filter/particle_filter.h"
#include "ijpf/filter/synthetic.h"
#include "ijpf/filter/trials.h"
#include "../../filter/src/kernels.h"

namespace ijpf::cli {
namespace {

struct BenchOptions {
  int particles = 10000;
  int iterations = 10000;
  int repeats = 20;
  int threads = 1;
  int pose_dims = 6;
  std::string filter = "paper";
  uint64_t seed = 1;
  // Identification as a run does it (issue 15): each repeat a fresh filter on a fresh system,
  // from the prior, given its first `moves` moves; the frequency is moves / (construction + updates).
  bool identification = false;
  int moves = 10;
  std::string prior = "broad";
  filter::ParticleFilterSettings posterior;  // --sweeps, --ess: the posterior filter's settings
};

int bench_filter(const BenchOptions& o) {
  using filter::ParticleFilterSettings;
  const bool online = o.filter == "rls" || o.filter == "kalman" || o.filter == "broyden";
  if (online && o.identification)
    throw std::invalid_argument("--identification: times the particle filter's identification; --filter " + o.filter +
                                " is timed per update without it");
  filter::Rng rng(o.seed);
  // A Model O-like system (condition 5, noise giving 5% prediction error for the truth) and a
  // narrow prior around it, as after the paper's offline distribution.
  const filter::SyntheticSystem system = filter::make_synthetic_system(o.pose_dims, 5.0, 0.05, rng);
  const filter::Prior prior = filter::narrow_prior(system, 0.2, rng);
  const std::vector<filter::Move> moves = filter::sample_moves(system, o.identification ? 0 : o.iterations, rng);

  ParticleFilterSettings s = o.posterior;
  s.particles = o.particles;
  s.threads = o.threads;
  s.sigma = system.residual_sigma;
  s.weighting = o.filter == "paper" ? ParticleFilterSettings::Weighting::kLatestMove
                                    : ParticleFilterSettings::Weighting::kPosterior;
  if (o.filter == "particle") {  // the posterior filter learning on, as `filter.online: particle`
    if (o.identification) throw std::invalid_argument("--identification: times identification; --filter particle is timed per update");
    s.forgetting = 0.8;
  }

  std::vector<double> hz;
  int rejected = 0;
  for (int r = 0; o.identification && r < o.repeats; ++r) {
    filter::Rng srng(o.seed, 2000 + r);
    const filter::SyntheticSystem sys = filter::make_synthetic_system(o.pose_dims, 5.0, 0.05, srng);
    const filter::Prior p = o.prior == "broad" ? filter::broad_prior(sys, srng) : filter::narrow_prior(sys, 0.2, srng);
    const std::vector<filter::Move> first = filter::sample_moves(sys, o.moves, srng);
    ParticleFilterSettings rs = s;
    rs.sigma = sys.residual_sigma;
    const auto t0 = std::chrono::steady_clock::now();
    filter::ParticleFilter pf(p, rs, filter::Rng(o.seed, 1000 + r));
    for (const filter::Move& m : first) rejected += pf.update(m).status != filter::Status::kOk;
    const auto t1 = std::chrono::steady_clock::now();
    hz.push_back(o.moves / std::chrono::duration<double>(t1 - t0).count());
    if ((r + 1) % 10 == 0 || r + 1 == o.repeats) std::fprintf(stderr, "repeat %d/%d: %.1f Hz\n", r + 1, o.repeats, hz.back());
  }
  // The online estimators of issue 19 (a control step's update), else the particle filter.
  auto make = [&](int r) -> std::unique_ptr<filter::Estimator> {
    if (o.filter == "rls" || o.filter == "kalman") {
      filter::KalmanSettings k;
      k.sigma = system.residual_sigma;
      if (o.filter == "rls") k.forgetting = 0.8;
      else k.process_std = 2.0;
      return std::make_unique<filter::KalmanJacobian>(prior, k);
    }
    if (o.filter == "broyden") return std::make_unique<filter::BroydenJacobian>(prior, filter::BroydenSettings{});
    return std::make_unique<filter::ParticleFilter>(prior, s, filter::Rng(o.seed, 1000 + r));
  };
  for (int r = 0; !o.identification && r < o.repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::unique_ptr<filter::Estimator> est = make(r);
    filter::Estimator& pf = *est;
    for (const filter::Move& m : moves) {
      const filter::StepReport rep = pf.update(m);
      if (rep.status != filter::Status::kOk)
        throw std::runtime_error(std::string("filter update failed: ") + to_string(rep.status));
    }
    const auto t1 = std::chrono::steady_clock::now();
    hz.push_back(o.iterations / std::chrono::duration<double>(t1 - t0).count());
    std::fprintf(stderr, "repeat %d/%d: %.1f Hz\n", r + 1, o.repeats, hz.back());
  }
  double mean = 0.0, var = 0.0;
  for (double h : hz) mean += h / hz.size();
  for (double h : hz) var += (h - mean) * (h - mean) / std::max<std::size_t>(1, hz.size() - 1);

  nlohmann::json out;
  out["particles"] = online ? 0 : o.particles;
  out["iterations"] = o.identification ? o.moves : o.iterations;
  if (o.identification) {
    out["mode"] = "identification";
    out["prior"] = o.prior;
    out["rejected_moves"] = rejected;
  }
  out["repeats"] = o.repeats;
  out["threads"] = o.threads;
  out["pose_dims"] = o.pose_dims;
  out["filter"] = o.filter;
  out["simd"] = filter::detail::kernels().name;
  out["hz_mean"] = std::round(mean * 10) / 10;
  out["hz_std"] = std::round(std::sqrt(var) * 10) / 10;
  std::cout << out.dump() << std::endl;
  return 0;
}

struct IdentifyOptions {
  std::string prior = "broad";
  int trials = 100;
  int moves = 10;
  int particles = 10000;
  int threads = 1;
  double noise = 0.03;
  double sigma_scale = 1.0;
  double roughening = 0.5;
  double epsilon = 0.15;
  double narrow = 0.2;
  std::vector<std::string> filters = {"exact", "posterior", "paper"};
  uint64_t seed = 1;
  filter::ParticleFilterSettings posterior;  // --sweeps, --ess
};

// Held-out prediction error after 1..moves moves over seeded synthetic systems, per estimator.
int bench_identify(const IdentifyOptions& o) {
  using filter::EstimatorKind;
  filter::TrialSettings t;
  t.prior = o.prior == "narrow" ? filter::TrialSettings::PriorKind::kNarrow
                                : filter::TrialSettings::PriorKind::kBroad;
  t.moves = o.moves;
  t.noise_fraction = o.noise;
  t.seed = o.seed;
  t.narrow_relative = o.narrow;
  filter::ParticleFilterSettings pf = o.posterior;
  pf.particles = o.particles;
  pf.threads = o.threads;
  pf.roughening = o.roughening;
  pf.convergence.epsilon = o.epsilon;
  nlohmann::json out;
  out["prior"] = o.prior;
  out["trials"] = o.trials;
  out["particles"] = o.particles;
  out["noise_fraction"] = o.noise;
  std::printf("%s prior, %d trials, %d particles, noise %.3f: held-out relative prediction error\n",
              o.prior.c_str(), o.trials, o.particles, o.noise);
  for (const std::string& name : o.filters) {
    const EstimatorKind kind = name == "exact"       ? EstimatorKind::kExact
                               : name == "posterior" ? EstimatorKind::kPosteriorFilter
                                                     : EstimatorKind::kPaperFilter;
    std::vector<std::vector<double>> err(o.moves + 1);
    std::vector<double> conv, truth;
    int converged_by_8 = 0, good_at_convergence = 0, within20_at5 = 0, within30_at8 = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < o.trials; ++i) {
      const filter::TrialResult r = filter::run_trial(i, t, kind, pf, o.sigma_scale);
      for (std::size_t k = 0; k < r.held_out_error.size(); ++k) err[k].push_back(r.held_out_error[k]);
      truth.push_back(r.truth_error);
      if (r.converged_at > 0) conv.push_back(r.converged_at);
      if (r.converged_at > 0 && r.converged_at <= 8) {
        ++converged_by_8;
        if (r.held_out_error[r.converged_at] < 0.1) ++good_at_convergence;
      }
      if (r.held_out_error.size() > 5 && r.held_out_error[5] < 0.2) ++within20_at5;
      if (r.held_out_error.size() > 8 && r.held_out_error[8] < 0.3) ++within30_at8;
      if ((i + 1) % 10 == 0) std::fprintf(stderr, "\r%s: %d/%d trials", name.c_str(), i + 1, o.trials);
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "\n");
    std::printf("%-10s moves:", name.c_str());
    for (int k = 1; k <= o.moves; ++k) std::printf(" %7d", k);
    std::printf("\n%-10s median:", "");
    nlohmann::json med = nlohmann::json::array(), p90 = nlohmann::json::array();
    for (int k = 1; k <= o.moves; ++k) {
      const double q = filter::quantile(err[k], 0.5);
      med.push_back(std::round(q * 1e4) / 1e4);
      std::printf(" %7.3f", q);
    }
    std::printf("\n%-10s    p90:", "");
    for (int k = 1; k <= o.moves; ++k) {
      const double q = filter::quantile(err[k], 0.9);
      p90.push_back(std::round(q * 1e4) / 1e4);
      std::printf(" %7.3f", q);
    }
    double mean_conv = 0.0;
    for (double c : conv) mean_conv += c / conv.size();
    std::printf("\n%-10s converged in %zu/%d trials (%d within 8 moves), mean %.2f moves; "
                "noise floor median %.3f; %.1f s\n",
                "", conv.size(), o.trials, converged_by_8, conv.empty() ? 0.0 : mean_conv,
                filter::quantile(truth, 0.5), secs);
    out[name] = {{"median", med}, {"p90", p90}, {"converged", conv.size()},
                 {"converged_within_8", converged_by_8},
                 {"mean_converged_moves", conv.empty() ? 0.0 : mean_conv},
                 {"converged_within_8_then_within_10pct", good_at_convergence},
                 {"within_20pct_after_5", within20_at5}, {"within_30pct_after_8", within30_at8}};
  }
  std::cout << out.dump() << std::endl;
  return 0;
}

// Standard normals per second of each kernel variant this CPU runs (the roughening noise is
// 18 of them per particle and iteration: the largest unavoidable cost of Algorithm 1).
int bench_rng(int count, int repeats) {
  const filter::detail::Kernels* all[3];
  const int n = filter::detail::available_kernels(all, 3);
  std::vector<float> out(static_cast<std::size_t>(count));
  nlohmann::json res = nlohmann::json::object();
  for (int v = 0; v < n; ++v) {
    uint64_t state[4 * filter::detail::kRngLanes];
    for (int i = 0; i < 4 * filter::detail::kRngLanes; ++i) state[i] = filter::mix64(i + 1);
    const std::size_t blocks = out.size() / filter::detail::kNormalsPerBlock;
    double best = 1e300;
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      all[v]->fill_normal(state, out.data(), blocks);
      const double ns = std::chrono::duration<double, std::nano>(
                            std::chrono::steady_clock::now() - t0).count() /
                        (blocks * filter::detail::kNormalsPerBlock);
      best = std::min(best, ns);
    }
    std::printf("%-8s %.3f ns per normal (best of %d)\n", all[v]->name, best, repeats);
    res[all[v]->name] = std::round(best * 1000) / 1000;
  }
  nlohmann::json line;
  line["ns_per_normal"] = res;
  std::cout << line.dump() << std::endl;
  return 0;
}

}  // namespace

void add_bench(CLI::App& app, Run* run) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks");
  bench->require_subcommand(1);
  add_bench_twin(*bench, run);
  add_bench_camera(*bench, run);
  add_bench_dynamixel(*bench, run);
  add_bench_table2(*bench, run);
  add_bench_soak(*bench, run);
  add_bench_run(*bench, run);
  add_bench_hil(*bench, run);
  CLI::App* f = bench->add_subcommand(
      "filter", "Particle filter frequency, timed as in the paper (section IV-E); prints one JSON "
                "line last");
  auto o = std::make_shared<BenchOptions>();
  f->add_option("--particles", o->particles, "Particles")->check(CLI::Range(2, 100000000))
      ->capture_default_str();
  f->add_option("--iterations", o->iterations, "Filter iterations per repeat")
      ->check(CLI::Range(1, 100000000))->capture_default_str();
  f->add_option("--repeats", o->repeats, "Repeats")->check(CLI::Range(1, 100000))
      ->capture_default_str();
  f->add_option("--threads", o->threads, "Threads")->check(CLI::Range(1, 1024))
      ->capture_default_str();
  f->add_option("--pose-dims", o->pose_dims, "3 (position) or 6 (position and rotation)")
      ->check(CLI::IsMember({3, 6}))->capture_default_str();
  f->add_option("--filter", o->filter,
                "paper: Algorithm 1 as written; posterior: the full-history filter; online estimators (issue 19): "
                "rls (forgetting 0.8), kalman (process noise 2 rad/m), broyden, particle (the posterior filter, forgetting 0.8)")
      ->check(CLI::IsMember({"paper", "posterior", "rls", "kalman", "broyden", "particle"}))->capture_default_str();
  add_seed_option(f, &o->seed, "Seed of the system, moves and filter");
  f->add_flag("--identification", o->identification,
              "Identification as in a run: per repeat a fresh system, prior and filter, its first --moves moves");
  f->add_option("--moves", o->moves, "--identification: moves per repeat")->check(CLI::Range(1, 1000))->capture_default_str();
  f->add_option("--prior", o->prior, "--identification: broad (workspace-wide) or narrow (the truth perturbed by 20%)")
      ->check(CLI::IsMember({"broad", "narrow"}))->capture_default_str();
  f->add_option("--sweeps", o->posterior.metropolis_sweeps, "posterior filter: Metropolis sweeps after each resampling")
      ->check(CLI::Range(0, 100))->capture_default_str();
  f->add_option("--ess", o->posterior.ess_threshold, "posterior filter: tempering keeps the ESS above this fraction")
      ->check(CLI::Range(0.01, 0.99))->capture_default_str();
  f->callback([run, o] { *run = [o] { return bench_filter(*o); }; });

  CLI::App* r = bench->add_subcommand(
      "rng", "Batched standard normals: ns per draw for each instruction set this CPU runs");
  auto count = std::make_shared<int>(1 << 22);
  auto reps = std::make_shared<int>(20);
  r->add_option("--count", *count, "Normals per repeat")->check(CLI::Range(32, 1 << 30))
      ->capture_default_str();
  r->add_option("--repeats", *reps, "Repeats")->check(CLI::Range(1, 10000))->capture_default_str();
  r->callback([run, count, reps] { *run = [count, reps] { return bench_rng(*count, *reps); }; });

  CLI::App* id = bench->add_subcommand(
      "identify", "Held-out prediction error after 1..N moves on seeded synthetic systems");
  auto io = std::make_shared<IdentifyOptions>();
  id->add_option("--prior", io->prior, "narrow (perturbed truth) or broad (workspace-wide)")
      ->check(CLI::IsMember({"narrow", "broad"}))->capture_default_str();
  id->add_option("--trials", io->trials, "Systems")->check(CLI::Range(1, 100000))->capture_default_str();
  id->add_option("--moves", io->moves, "Moves per trial")->check(CLI::Range(1, 1000))->capture_default_str();
  id->add_option("--particles", io->particles, "Particles")->check(CLI::Range(2, 100000000))->capture_default_str();
  id->add_option("--threads", io->threads, "Threads")->check(CLI::Range(1, 1024))->capture_default_str();
  id->add_option("--noise", io->noise, "Noise: the truth's relative prediction error")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  id->add_option("--sigma-scale", io->sigma_scale, "Filter sigma / true residual std")
      ->check(CLI::PositiveNumber)->capture_default_str();
  id->add_option("--roughening", io->roughening, "Algorithm 1 roughening scale")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  id->add_option("--epsilon", io->epsilon, "Convergence: relative one-step prediction error")
      ->check(CLI::PositiveNumber)->capture_default_str();
  id->add_option("--narrow", io->narrow, "Narrow prior std relative to |truth|")
      ->check(CLI::PositiveNumber)->capture_default_str();
  id->add_option("--filters", io->filters, "Estimators: exact, posterior, paper")
      ->check(CLI::IsMember({"exact", "posterior", "paper"}))->capture_default_str();
  add_seed_option(id, &io->seed, "Seed");
  id->add_option("--sweeps", io->posterior.metropolis_sweeps, "posterior filter: Metropolis sweeps after each resampling")
      ->check(CLI::Range(0, 100))->capture_default_str();
  id->add_option("--ess", io->posterior.ess_threshold, "posterior filter: tempering keeps the ESS above this fraction")
      ->check(CLI::Range(0.01, 0.99))->capture_default_str();
  id->callback([run, io] { *run = [io] { return bench_identify(*io); }; });
}

}  // namespace ijpf::cli
