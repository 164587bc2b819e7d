#pragma once

// PerceptionConfig: every tunable of the agent's perception, with its documented default.
// Nothing here names the Pong geometry: lengths that must scale with the world are given
// relative to the frame the agent sees. Validate() once before use (LearnPerception does).

#include "agent/perception/components.h"
#include "pong/common/status.h"

namespace bootstrap::perception {

struct PerceptionConfig {
  // --- Learning period (motor babbling, see babbler.h) ---
  // Steps of babbling whose frames vote for the per-pixel mode (the static-world model).
  // Range: >= 1. The world is reset whenever an episode ends.
  int background_steps = 1500;
  // Further steps of babbling, observed with the learned background, over which trackers are
  // formed and their percepts split into static and dynamic ones. Range: >= 1.
  int tracking_steps = 2000;
  // Each babbling action is held for a number of steps drawn uniformly from
  // [hold_min_fraction, hold_max_fraction] x frame height (at least 1), so that a paddle of any
  // speed >= 1 px/step sweeps far from where it started. Range: 0 < min <= max <= 4.
  double hold_min_fraction = 0.125;
  double hold_max_fraction = 0.5;
  // A pixel on in most background frames is background only if it was never off for more
  // than this many consecutive frames (background_model.h): pixel noise turns a static pixel
  // off for single frames (8 in a row at noise 0.01: probability 1e-16 per frame), while a
  // paddle that rests against a wall uncovers its pixels whenever babbling takes it away, for
  // a hold of hold_min_fraction x frame height steps (12 on a 100-row field) or more.
  // Range: >= 1.
  int background_max_off_run = 8;

  // --- Components ---
  // Pixel connectivity of the connected components of active pixels.
  Connectivity connectivity = Connectivity::kEight;
  // Components with fewer pixels are noise and ignored. Range: >= 1.
  int min_component_area = 3;

  // --- Trackers ---
  // Association threshold delta: a component's centroid must be within this distance (px) of
  // a tracker's last position, or of that position moved on by its last velocity, to support
  // it. Range: > 0.
  double delta = 12.0;
  // A component may support a tracker only if their areas differ by at most this factor
  // (so a puck merged into a paddle never supports the puck's tracker). Range: >= 1.
  double max_area_ratio = 2.0;
  // Steps a tracker survives without support; it reacquires within delta (paper: 2).
  // Range: >= 0.
  int persistence = 2;
  // A centroid coordinate changes when it moves more than this (px). Range: > 0.
  double position_tolerance = 0.5;
  // Area and perimeter change when they move by more than this fraction. Range: > 0.
  double shape_tolerance = 0.25;
  // A percept joins the tracker's change set Delta only when it stays beyond its tolerance of
  // the last confirmed value on this many consecutive clean observations (filters pixel
  // noise, which lasts one frame); the first reference value is the median of this many
  // first clean observations. Range: 1..8.
  int change_confirmation = 3;
  // At run time, while objects touch (the puck against a paddle: one component), locate each
  // of them inside the component by its shape (the rectangle of its learned area and
  // perimeter; its learned static x or y pins that coordinate) instead of holding its last clean
  // position (learned_perceiver.h, contact_split.h). The learning period never splits.
  bool track_through_contact = true;

  // --- Objects ---
  // Trackers with fewer clean observations than this are not evidence for an object.
  // Range: >= 1.
  int min_tracker_observations = 10;
  // An object is persistent (yields surface variables) if its trackers were supported in at
  // least this fraction of the tracking-period frames. Range: (0, 1].
  double min_presence = 0.5;
  // A tracker re-identifies an object when each of the object's static percepts agrees: a
  // position within identity_position_tolerance px, area and perimeter within
  // identity_shape_tolerance x the object's value (wider than shape_tolerance, so that one
  // noisy frame still re-identifies; among several candidates the closest wins). Objects are
  // formed from the learning-period trackers' means with identity_position_tolerance and
  // the tight shape_tolerance. Range: both > 0.
  double identity_position_tolerance = 12.0;
  double identity_shape_tolerance = 0.5;
  // Count alike objects seen at once: an object whose trackers were supported on about n
  // times as many frames as the tracking period had (presence rounded to n >= 2) becomes n
  // objects with the same static percepts (two pucks), named "p", "p2". Off for the one-shot
  // agent (its Table I is the paper's); on in the learning periods of representation
  // iteration. On a world with one of each, presences stay at or below 1: nothing changes.
  bool count_instances = false;

  // kInvalidArgument naming the first field out of range.
  p2p::Status Validate() const;
};

}  // namespace bootstrap::perception
