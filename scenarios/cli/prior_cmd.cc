// `ijpf prior`: the prior distribution of inverse Jacobians from the kinematic model of the hand
// (paper, section III-C), written as a prior file (docs/prior-format.md).
#include <cstdio>
#include <iostream>
#include <string>

#include "commands.h"
#include "ijpf/filter/prior.h"
#include "ijpf/sim/kinematic_prior.h"

namespace ijpf::cli {
namespace {

struct PriorOptions {
  std::string hand = "urdf/model_o.urdf";
  std::string out;
  sim::PriorSettings settings;
  bool quiet = false;
};

int make_prior(const PriorOptions& o) {
  const sim::HandModel hand = sim::load_hand_model(o.hand);
  int last = -1;
  auto progress = [&](std::int64_t done, std::int64_t total) {
    if (o.quiet) return;
    const int pct = static_cast<int>(100 * done / total);
    if (pct == last) return;
    last = pct;
    const int bar = pct / 4;
    std::fprintf(stderr, "\r[%-25s] %3d%%  %lld / %lld samples", std::string(bar, '#').c_str(), pct,
                 static_cast<long long>(done), static_cast<long long>(total));
    if (done == total) std::fprintf(stderr, "\n");
  };
  sim::PriorReport report;
  const filter::Prior prior = sim::make_kinematic_prior(hand, o.settings, &report, progress);
  filter::save_prior(prior, o.out);
  std::fprintf(stderr, "%s: %lld samples (%lld drawn again: no hand-object system) in %.1f s\n",
               o.out.c_str(), static_cast<long long>(report.accepted),
               static_cast<long long>(report.rejected), report.seconds);
  return 0;
}

}  // namespace

void add_prior(CLI::App& app, Run* run) {
  CLI::App* c = app.add_subcommand("prior", "Make the prior of inverse Jacobians from the hand's kinematic model");
  auto o = std::make_shared<PriorOptions>();
  c->add_option("--hand", o->hand, "Hand description")->check(CLI::ExistingFile)->capture_default_str();
  c->add_option("--out", o->out, "Prior file to write")->required();
  c->add_option("--samples", o->settings.samples, "Hand-object systems to sample")
      ->check(CLI::Range(int64_t{2}, int64_t{1000000000}))->capture_default_str();
  c->add_option("--pose-dims", o->settings.pose_dims, "3 (position) or 6 (position and rotation)")
      ->check(CLI::IsMember({3, 6}))->capture_default_str();
  add_seed_option(c, &o->settings.seed, "Seed");
  c->add_option("--threads", o->settings.threads, "Threads (0: all)")->check(CLI::Range(0, 1024))->capture_default_str();
  c->add_flag("--quiet", o->quiet, "No progress bar");
  c->callback([run, o] { *run = [o] { return make_prior(*o); }; });
}

}  // namespace ijpf::cli
