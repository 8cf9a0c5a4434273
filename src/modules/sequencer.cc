#include "modules/sequencer.h"

namespace td3sim::modules {

using td3::Stage;

Sequencer::Sequencer(const Targets& units, Observer* observer, td3::Datapath& datapath,
                     bool parallel_heads, Flow flow, WeightUpdate weight_update)
    : observer_(observer),
      datapath_(datapath),
      flow_(flow),
      timeline_(units, *this, datapath.config().optimizer, parallel_heads, weight_update) {}

void Sequencer::begin_stage(Stage s) {
  timeline_.begin_stage(s);
  if (observer_) observer_->stage_begins(s);
}

void Sequencer::close_stage() {
  timeline_.close_stage();
  if (observer_) observer_->stage_ends();
}

void Sequencer::run(const td3::Program& program, const Boundary& boundary) {
  struct Issue {
    Sequencer& q;
    const Boundary& boundary;
    void operator()(Stage s) const {
      q.close_stage();
      if (boundary) boundary(s);
      q.begin_stage(s);
    }
    void operator()(const td3::GemmOp& g) const { q.timeline_.gemm(g); }
    void operator()(const td3::LossOp& l) const { q.timeline_.loss(l.fp); }
    void operator()(const td3::UpdateOp& u) const { q.timeline_.update(u.fp); }
    void operator()(const td3::NoiseOp& n) const { q.timeline_.noise(n); }
    void operator()(const td3::SampleOp& s) const { q.timeline_.sample(s); }
  };
  for (const td3::Op& op : program) std::visit(Issue{*this, boundary}, op);
}

void Sequencer::decide(const std::vector<float>& state, bool random, std::vector<float>& action,
                       bool within_training) {
  const int64_t state_bytes = static_cast<int64_t>(state.size() * sizeof(float));
  begins(Command::decide);
  begin_stage(Stage::decision);
  timeline_.advance(timeline_.memory(Unit::intermediate_buffer, true, state_bytes, 0));
  close_stage();
  run(datapath_.decide(state, random, action), {});
  close_stage();
  if (!within_training) timeline_.drain();
  ends(Command::decide);
}

void Sequencer::store(const std::vector<float>& transition) {
  begins(Command::store);
  begin_stage(Stage::store);
  timeline_.advance(timeline_.store(transition));
  close_stage();
  ends(Command::store);
}

void Sequencer::train(const Boundary& boundary) {
  begins(Command::train);
  const bool updates_actor = datapath_.next_train_updates_actor();
  Boundary settled;
  if (boundary && flow_ == Flow::overlapped) {
    settled = [&](Stage next) {
      if (td3::policy_settled(next, updates_actor)) boundary(next);
    };
  }
  run(datapath_.train(), settled);
  close_stage();
  timeline_.drain();
  timeline_.advance(0);
  ends(Command::train);
}

}  // namespace td3sim::modules
