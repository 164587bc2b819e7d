#include "agent/perception/object_discovery.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

namespace bootstrap::perception {
namespace {

// An object being formed: its trackers' percept sets and observation-weighted mean values.
struct Cluster {
  PerceptSet static_percepts = PerceptSet::All();
  PerceptSet dynamic_percepts;
  PerceptValues weighted_sums{};
  double observations = 0;
  int64_t supported_steps = 0;

  PerceptValues Mean() const {
    PerceptValues m{};
    for (size_t i = 0; i < m.size(); ++i) m[i] = weighted_sums[i] / observations;
    return m;
  }
};

enum class Group { kStaticX = 0, kMover = 1, kOther = 2 };

Group GroupOf(const ObjectModel& o) {
  if (o.static_percepts.Contains(Percept::kX)) return Group::kStaticX;
  if (o.dynamic_percepts.Contains(Percept::kX) && o.dynamic_percepts.Contains(Percept::kY)) {
    return Group::kMover;
  }
  return Group::kOther;
}

}  // namespace

std::vector<ObjectModel> DiscoverObjects(std::span<const Tracker> trackers, int64_t tracking_frames,
                                         int frame_width, const DiscoveryParams& params) {
  // Longest-observed trackers first (ties by id), so each object is seeded by good evidence.
  std::vector<const Tracker*> order;
  for (const Tracker& t : trackers) {
    if (t.clean_observations() >= params.min_tracker_observations) order.push_back(&t);
  }
  std::sort(order.begin(), order.end(), [](const Tracker* a, const Tracker* b) {
    if (a->clean_observations() != b->clean_observations()) {
      return a->clean_observations() > b->clean_observations();
    }
    return a->id() < b->id();
  });

  std::vector<Cluster> clusters;
  for (const Tracker* t : order) {
    const PerceptValues mean = t->MeanValues();
    std::optional<size_t> best;
    double best_distance = 0;
    for (size_t k = 0; k < clusters.size(); ++k) {
      ObjectModel probe;
      probe.static_percepts = clusters[k].static_percepts & t->static_percepts();
      probe.values = clusters[k].Mean();
      const std::optional<double> d = IdentityDistance(probe, mean, params.identity);
      if (d && (!best || *d < best_distance)) {
        best = k;
        best_distance = *d;
      }
    }
    if (!best) {
      best = clusters.size();
      clusters.emplace_back();
    }
    Cluster& c = clusters[*best];
    c.static_percepts = c.static_percepts & t->static_percepts();
    c.dynamic_percepts = c.dynamic_percepts | t->dynamic_percepts();
    const double n = t->clean_observations();
    for (size_t i = 0; i < mean.size(); ++i) c.weighted_sums[i] += n * mean[i];
    c.observations += n;
    c.supported_steps += t->supported_steps();
  }

  std::vector<ObjectModel> objects;
  for (const Cluster& c : clusters) {
    const double presence =
        static_cast<double>(c.supported_steps) / static_cast<double>(tracking_frames);
    if (presence < params.min_presence) continue;
    ObjectModel o;
    o.dynamic_percepts = c.dynamic_percepts;
    o.static_percepts = c.dynamic_percepts.Complement();
    o.values = c.Mean();
    const int instances =
        params.count_instances ? std::max(1, static_cast<int>(std::floor(presence + 0.5))) : 1;
    o.presence = presence / instances;
    for (int i = 0; i < instances; ++i) objects.push_back(o);
  }

  constexpr auto kX = static_cast<size_t>(Percept::kX);
  constexpr auto kArea = static_cast<size_t>(Percept::kArea);
  constexpr auto kPerimeter = static_cast<size_t>(Percept::kPerimeter);
  std::stable_sort(objects.begin(), objects.end(), [](const ObjectModel& a, const ObjectModel& b) {
    const Group ga = GroupOf(a);
    const Group gb = GroupOf(b);
    if (ga != gb) return ga < gb;
    if (ga == Group::kStaticX && a.values[kX] != b.values[kX]) return a.values[kX] < b.values[kX];
    if (a.values[kArea] != b.values[kArea]) return a.values[kArea] > b.values[kArea];
    return a.values[kPerimeter] > b.values[kPerimeter];
  });

  std::map<std::string, int> uses;
  for (ObjectModel& o : objects) {
    const char* base = "o";
    switch (GroupOf(o)) {
      case Group::kStaticX:
        base = 2 * o.values[kX] < frame_width ? "l" : "r";
        break;
      case Group::kMover:
        base = "p";
        break;
      case Group::kOther:
        base = "o";
        break;
    }
    const int n = ++uses[base];
    // The suffix is formatted into a buffer: GCC 12 warns falsely (-Wrestrict) on
    // std::string appends here.
    char name[32];
    if (n == 1) {
      std::snprintf(name, sizeof(name), "%s", base);
    } else {
      std::snprintf(name, sizeof(name), "%s%d", base, n);
    }
    o.name = name;
  }
  return objects;
}

std::vector<SurfaceVariable> SurfaceVariablesOf(std::span<const ObjectModel> objects) {
  std::vector<SurfaceVariable> variables;
  for (size_t k = 0; k < objects.size(); ++k) {
    for (Percept p : kAllPercepts) {
      if (!objects[k].dynamic_percepts.Contains(p)) continue;
      std::string name(PerceptName(p));
      name.push_back('_');
      name.append(objects[k].name);
      variables.push_back({std::move(name), k, p});
    }
  }
  return variables;
}

}  // namespace bootstrap::perception
