#include "agent/experiment/ground_truth_perceiver.h"

#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>

namespace bootstrap::experiment {
namespace {

// The true objects the reference names, with their variables' object names, in perception's
// order (static-x objects left to right, then the movers).
struct Named {
  const char* truth;
  const char* name;
  bool x;  // x is a variable (a mover); y always is
};
constexpr Named kNamed[] = {{"left_paddle", "l", false},
                            {"right_paddle", "r", false},
                            {"puck", "p", true},
                            {"puck2", "p2", true}};

std::vector<std::string> NamedObjects(const pong::v1::GroundTruth& truth) {
  std::vector<std::string> objects;
  for (const Named& n : kNamed) {
    for (const auto& o : truth.objects()) {
      if (o.name() == n.truth) objects.emplace_back(n.truth);
    }
  }
  return objects;
}

// The centre of the object's rendered pixels.
double Centre(double corner, uint32_t size) { return std::floor(corner + 0.5) + (size - 1) / 2.0; }

}  // namespace

p2p::Result<std::unique_ptr<runtime::WatchingPerceiver>> GroundTruthPerceiver::Create(
    pong::client::Client& client, std::function<uint64_t()> world) {
  auto truth = client.GetGroundTruth(world());
  if (!truth.ok()) {
    if (truth.status().code() == p2p::StatusCode::kUnavailable) return truth.status();
    return p2p::FailedPrecondition(
        fmt::format("the truth arm reads the world's true state, which the server refused: {} "
                    "(start pong-server with --ground-truth)",
                    truth.status().message()));
  }
  return std::unique_ptr<runtime::WatchingPerceiver>(
      new GroundTruthPerceiver(client, std::move(world), NamedObjects(*truth)));
}

GroundTruthPerceiver::GroundTruthPerceiver(pong::client::Client& client,
                                           std::function<uint64_t()> world,
                                           std::vector<std::string> objects)
    : client_(client), world_(std::move(world)), objects_(std::move(objects)) {
  for (const std::string& object : objects_) {
    for (const Named& n : kNamed) {
      if (object != n.truth) continue;
      if (n.x) names_.push_back(fmt::format("x_{}", n.name));
      names_.push_back(fmt::format("y_{}", n.name));
    }
  }
  values_.assign(names_.size(), std::numeric_limits<double>::quiet_NaN());
}

void GroundTruthPerceiver::BeginEpisode() { episode_frame_ = -1; }

void GroundTruthPerceiver::Observe(p2p::BitFrameView /*frame*/) {
  const int64_t frame = frames_++;
  ++episode_frame_;
  std::fill(values_.begin(), values_.end(), std::numeric_limits<double>::quiet_NaN());
  // A failed read leaves the values unknown; the trial's next step meets the same server.
  auto truth = client_.GetGroundTruth(world_());
  if (!truth.ok()) return;
  size_t v = 0;
  for (const std::string& object : objects_) {
    const Named* named = nullptr;
    for (const Named& n : kNamed) {
      if (object == n.truth) named = &n;
    }
    for (const auto& o : truth->objects()) {
      if (o.name() != object) continue;
      if (named->x) values_[v] = Centre(o.x(), o.width());
      values_[v + (named->x ? 1 : 0)] = Centre(o.y(), o.height());
    }
    v += named->x ? 2 : 1;
  }
  if (!notice_) {
    const std::vector<std::string> now = NamedObjects(*truth);
    if (now != objects_) {
      std::string list;
      for (const auto& n : now) list += (list.empty() ? "" : ", ") + n;
      notice_ = perception::ChangeNotice{perception::ChangeSignal::kNewObject, frame,
                                         episode_frame_, "the true objects are now " + list};
    }
  }
}

std::string GroundTruthPerceiver::Describe() const {
  std::string objects;
  for (const auto& o : objects_) objects += (objects.empty() ? "" : ", ") + o;
  std::string surface;
  for (const auto& n : names_) surface += (surface.empty() ? "" : " ") + n;
  return fmt::format("ground truth: objects {}; surface variables {}", objects, surface);
}

decltype(runtime::TrialSpec::reference_perception) TruthArmPerception() {
  return [](pong::client::Client& client, const std::function<uint64_t()>& world, int) {
    return GroundTruthPerceiver::Create(client, world);
  };
}

}  // namespace bootstrap::experiment
