// XCSF's evolution (paper section 3.1; docs/DESIGN.md section 4): the genetic algorithm in the
// match set, GA subsumption, insertion and deletion by vote.

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/check.hpp"
#include "learners/ellipsoid.hpp"
#include "learners/xcsf.hpp"
#include "learners/xcsf_detail.hpp"

namespace xcsfarm::learners {

using namespace detail;

void Xcsf::run_ga(XcsfWorkspace& w, Rng& rng) {
  double stamp_sum = 0.0, numerosity_sum = 0.0;
  for (const int i : w.match_) {
    const auto num = static_cast<double>(stats_[i].numerosity);
    stamp_sum += static_cast<double>(stats_[i].time_stamp) * num;
    numerosity_sum += num;
  }
  const double since = static_cast<double>(iteration_) - stamp_sum / numerosity_sum;
  if (options_.ga_trigger == GaTrigger::kAtLeast ? since < options_.theta_ga
                                                 : since <= options_.theta_ga) {
    return;
  }
  for (const int i : w.match_) stats_[i].time_stamp = iteration_;
  ++events_.ga_events;

  init_child(w.children_[0], select_parent(w, rng));
  init_child(w.children_[1], select_parent(w, rng));
  if (!condensing_) {
    if (uniform(rng) < options_.chi) crossover(w.children_[0], w.children_[1], rng);
    mutate(w.children_[0], rng);
    mutate(w.children_[1], rng);
  }
  // As in the authors' implementation, room is made before insertion, so offspring survive it.
  make_room(w, 2, rng);
  for (Child& c : w.children_) {
    finish_child(c);
    place_child(w, c, rng);
  }
}

// Tournament selection: every micro-classifier enters with probability tau, so a field of
// numerosity k enters with 1 - (1 - tau)^k; the entrant with the highest fitness per
// micro-classifier wins. Repeats when nobody entered.
int Xcsf::select_parent(const XcsfWorkspace& w, Rng& rng) const {
  // With the young-field gate, young fields do not compete while an older one matches.
  bool skip_young = false;
  if (options_.young_field_gate) {
    for (const int i : w.match_) skip_young = skip_young || !young(stats_[i], options_.beta);
  }
  while (true) {
    int best = -1;
    double best_fitness = 0.0;
    for (const int i : w.match_) {
      const FieldStats& s = stats_[i];
      if (skip_young && young(s, options_.beta)) continue;
      const double enter = 1.0 - stay_out_[static_cast<std::size_t>(s.numerosity)];
      if (uniform(rng) >= enter) continue;
      const double f = s.fitness / static_cast<double>(s.numerosity);
      if (best < 0 || f > best_fitness) {
        best = i;
        best_fitness = f;
      }
    }
    if (best >= 0) return best;
  }
}

void Xcsf::init_child(Child& child, int parent) const {
  child.parent = parent;
  std::copy_n(centre(parent), geo_stride_, child.geometry.begin());
  std::copy_n(stretches(parent), gen_stride_, child.genome.begin());
  std::copy_n(weights(parent), w_stride_, child.weights.begin());
  // A fresh gain matrix V0 (as the authors' Java XCSF reproduces an RLS prediction): the
  // offspring's condition differs from its parent's, so it must be free to re-fit its weights.
  if (options_.offspring_gain_reset) {
    reset_gain(child.gain.data());
  } else {
    std::copy_n(gains_.begin() + static_cast<std::ptrdiff_t>(parent) * v_stride_, v_stride_,
                child.gain.begin());
  }
  shift_offset(child, -1.0);
  const FieldStats& p = stats_[parent];
  child.stats = FieldStats{};
  child.stats.fitness = kOffspringFitness * p.fitness / static_cast<double>(p.numerosity);
  child.stats.error = p.error;
  child.stats.set_size = p.set_size;
  child.stats.time_stamp = iteration_;
  if (options_.mutation_shape == MutationShape::kParent && !condensing_) {
    std::copy_n(stretches(parent), n_, child.parent_stretches.begin());
    rotation_from_angles(n_, angles(parent), options_.rotation_order, child.parent_rotation.data());
  }
}

// Uniform crossover of centre, stretches and angles; both offspring get the parents' mean
// weights, error and fitness.
void Xcsf::crossover(Child& a, Child& b, Rng& rng) const {
  for (int j = 0; j < n_; ++j) {
    if (uniform(rng) < 0.5) std::swap(a.geometry[j], b.geometry[j]);
  }
  for (int j = 0; j < gen_stride_; ++j) {
    if (uniform(rng) < 0.5) std::swap(a.genome[j], b.genome[j]);
  }
  for (int j = 0; j < w_stride_; ++j) {
    const double mean = 0.5 * (a.weights[j] + b.weights[j]);
    a.weights[j] = mean;
    b.weights[j] = mean;
  }
  const double error = 0.5 * (a.stats.error + b.stats.error);
  const double fitness = 0.5 * (a.stats.fitness + b.stats.fitness);
  a.stats.error = b.stats.error = error;
  a.stats.fitness = b.stats.fitness = fitness;
}

// Per-allele mutation with probability mu (docs/DESIGN.md section 4): the centre moves by a
// transform R S applied to u, u_k ~ U[-1, 1) for each mutated centre allele k (else 0), clamped to
// [0, 1] (R S the parent's from before crossover, or the offspring's own: mutation_shape); a
// stretch is multiplied by U[1, 2) or U[0.5, 1); an angle moves by +-U(0, pi/4), wrapped to
// [0, 2 pi).
void Xcsf::mutate(Child& child, Rng& rng) const {
  double* c = child.geometry.data();
  double* stretch = child.genome.data();
  double* angle = stretch + n_;
  const bool parent_shape = options_.mutation_shape == MutationShape::kParent;
  if (!parent_shape)
    rotation_from_angles(n_, angle, options_.rotation_order, child.rotation.data());
  const double* shape_stretch = parent_shape ? child.parent_stretches.data() : stretch;
  const double* shape_rotation =
      parent_shape ? child.parent_rotation.data() : child.rotation.data();
  for (int k = 0; k < n_; ++k) {
    if (uniform(rng) >= options_.mu) continue;
    const double step = uniform(rng, -1.0, 1.0) * shape_stretch[k];
    const double* axis = shape_rotation + k * n_;
    for (int j = 0; j < n_; ++j) c[j] += step * axis[j];
  }
  for (int j = 0; j < n_; ++j) c[j] = std::clamp(c[j], 0.0, 1.0);
  for (int k = 0; k < n_; ++k) {
    if (uniform(rng) >= options_.mu) continue;
    stretch[k] *= uniform(rng) < 0.5 ? uniform(rng, 1.0, 2.0) : uniform(rng, 0.5, 1.0);
  }
  for (int a = 0; a < angle_count(n_); ++a) {
    if (uniform(rng) >= options_.mu) continue;
    const double step = uniform(rng, 0.0, kMaxAngleStep);
    angle[a] = wrap_angle(angle[a] + (uniform(rng) < 0.5 ? step : -step));
  }
}

// With centred input and an offset, field i predicts y = W (x - c_i) + b. While the GA moves
// centres, an offspring carries its linear function in absolute form, b - W c, so that crossover
// averages functions and a moved centre keeps its parent's prediction: sign -1 converts to
// absolute form with the current centre, +1 back.
void Xcsf::shift_offset(Child& child, double sign) const {
  if (dims_.prediction_input != PredictionInput::kCentredCondition || !options_.offset) return;
  double* b = child.weights.data() + p_ * m_;
  for (int j = 0; j < p_; ++j) {
    const double* column = child.weights.data() + j * m_;
    for (int o = 0; o < m_; ++o) b[o] += sign * column[o] * child.geometry[j];
  }
}

void Xcsf::finish_child(Child& child) const {
  shift_offset(child, 1.0);
  const double* stretch = child.genome.data();
  shape_from_genome(n_, stretch, stretch + n_, options_.rotation_order,
                    child.geometry.data() + 2 * n_, child.geometry.data() + n_,
                    child.rotation.data());
}

bool Xcsf::can_subsume(int i) const {
  const FieldStats& s = stats_[i];
  return static_cast<double>(s.experience) > options_.theta_sub && s.error < options_.eps0;
}

bool Xcsf::subsumes(int i, const Child& child, double* scratch) const {
  return can_subsume(i) &&
         contains(n_, centre(i), shape(i), child.geometry.data(), child.genome.data(),
                  child.rotation.data(), options_.containment_tolerance, scratch);
}

int Xcsf::find_identical(const XcsfWorkspace& w, const Child& child, bool in_match_set) const {
  const auto identical = [&](int i) {
    return std::equal(child.geometry.begin(), child.geometry.begin() + n_, centre(i)) &&
           std::equal(child.genome.begin(), child.genome.end(), stretches(i));
  };
  if (in_match_set) {
    for (const int i : w.match_) {
      if (identical(i)) return i;
    }
    return -1;
  }
  // The first centre coordinate from the contiguous structure-of-arrays copy rules most out.
  const double first = child.geometry[0];
  for (int i = 0; i < macro_size(); ++i) {
    if (index_.first_centre(i) == first && identical(i)) return i;
  }
  return -1;
}

// GA subsumption of an offspring that matches x: by an offspring's parent that can subsume it,
// else by a random match-set field that can. Otherwise insertion: an identical condition (in the
// match set when the offspring matches x, else in the population) gains a micro-classifier, or
// the offspring is added as a new field.
void Xcsf::place_child(XcsfWorkspace& w, const Child& child, Rng& rng) {
  const bool matches = match_distance(n_, child.geometry.data(), child.geometry.data() + n_,
                                      child.geometry.data() + 2 * n_, w.x_.data()) < 1.0;
  double* scratch = w.point_.data();
  int host = -1;
  if (matches) {
    for (const Child& c : w.children_) {
      if (host < 0 && c.parent >= 0 && subsumes(c.parent, child, scratch)) host = c.parent;
    }
    if (host < 0) {
      int candidates = 0;
      for (const int i : w.match_) candidates += subsumes(i, child, scratch) ? 1 : 0;
      if (candidates > 0) {
        int pick = static_cast<int>(uniform(rng) * candidates);
        for (const int i : w.match_) {
          if (subsumes(i, child, scratch) && pick-- == 0) {
            host = i;
            break;
          }
        }
      }
    }
  }
  if (host >= 0) {
    ++events_.offspring_subsumed;
  } else {
    host = find_identical(w, child, matches);
    if (host >= 0) ++events_.offspring_merged;
  }
  if (host >= 0) {
    ++stats_[host].numerosity;
    ++micro_;
    return;
  }
  ++events_.offspring_inserted;
  append_field(child.geometry.data(), child.genome.data(), child.weights.data(), child.gain.data(),
               child.stats, &w.tracker_);
}

void Xcsf::append_field(const double* geometry, const double* genome, const double* w,
                        const double* v, const FieldStats& stats, MatchTracker* keep) {
  XCSFARM_CHECK(macro_size() < capacity_, "population storage overflow");
  geometry_.insert(geometry_.end(), geometry, geometry + geo_stride_);
  genome_.insert(genome_.end(), genome, genome + gen_stride_);
  weights_.insert(weights_.end(), w, w + w_stride_);
  gains_.insert(gains_.end(), v, v + v_stride_);
  stats_.push_back(stats);
  micro_ += stats.numerosity;
  sync_box(macro_size() - 1, keep);
}

// Deletion by vote (roulette over micro-classifiers): vote = set_size * numerosity, times
// mean_fitness / (fitness / numerosity) for experienced fields (experience >= theta_del) whose
// fitness per micro-classifier is below delta * mean_fitness. As in the authors' Java XCSF, one
// roulette wheel serves all the deletions of one call, and fields left empty are removed at the
// end; with deletion_votes kFixed (Java) the votes stay as they were at the call's start and a
// spin that lands on an emptied field is repeated, with kUpdated a field that loses a
// micro-classifier gets its vote recomputed.
void Xcsf::make_room(XcsfWorkspace& w, int count, Rng& rng) {
  std::int64_t excess = micro_ + count - options_.max_population;
  if (excess <= 0 || micro_ <= 0) return;
  constexpr int kBlock = 64;
  const int fields = macro_size();
  // Four interleaved partial sums (no long dependency chain; fixed order, so deterministic).
  double f0 = 0.0, f1 = 0.0, f2 = 0.0, f3 = 0.0;
  int i = 0;
  for (; i + 4 <= fields; i += 4) {
    f0 += stats_[i].fitness;
    f1 += stats_[i + 1].fitness;
    f2 += stats_[i + 2].fitness;
    f3 += stats_[i + 3].fitness;
  }
  for (; i < fields; ++i) f0 += stats_[i].fitness;
  const double mean_fitness = ((f0 + f1) + (f2 + f3)) / static_cast<double>(micro_);
  const double low_fitness = options_.delta * mean_fitness;
  const auto vote_of = [&](const FieldStats& s) {
    const auto num = static_cast<double>(s.numerosity);
    double vote = s.set_size * num;
    // fitness / num < delta * mean, without a division for the common case.
    if (static_cast<double>(s.experience) >= options_.theta_del && s.fitness < low_fitness * num) {
      vote *= mean_fitness / std::max(s.fitness / num, 1e-300);
    }
    return vote;
  };
  std::vector<double>& scratch = w.scratch_;
  std::vector<double>& block_sums = w.block_sums_;
  scratch.resize(stats_.size());
  for (int k = 0; k < fields; ++k) scratch[k] = vote_of(stats_[k]);
  // The wheel: sums of blocks of kBlock fields.
  const int blocks = (fields + kBlock - 1) / kBlock;
  block_sums.resize(static_cast<std::size_t>(blocks));
  for (int b = 0; b < blocks; ++b) {
    const int end = std::min(fields, (b + 1) * kBlock);
    const double* v = scratch.data();
    double q0 = 0.0, q1 = 0.0, q2 = 0.0, q3 = 0.0;
    int k = b * kBlock;
    for (; k + 4 <= end; k += 4) {
      q0 += v[k];
      q1 += v[k + 1];
      q2 += v[k + 2];
      q3 += v[k + 3];
    }
    for (; k < end; ++k) q0 += v[k];
    block_sums[b] = (q0 + q1) + (q2 + q3);
  }
  const bool fixed_votes = options_.deletion_votes == DeletionVotes::kFixed;
  // Fixed votes: spins that land on a field emptied in this call are repeated; past this many in
  // a row (votes left only on emptied fields) the last field that has micro-classifiers goes.
  constexpr int kMaxRespins = 1000;
  int respins = 0;
  bool emptied = false;
  while (excess > 0 && micro_ > 0) {
    double vote_sum = 0.0;
    for (int b = 0; b < blocks; ++b) vote_sum += block_sums[b];
    const double pick = uniform(rng) * vote_sum;
    int block = blocks - 1;
    double running = 0.0;
    for (int b = 0; b < blocks; ++b) {
      if (running + block_sums[b] > pick) {
        block = b;
        break;
      }
      running += block_sums[b];
    }
    const int end = std::min(fields, (block + 1) * kBlock);
    int victim = -1;
    for (int k = block * kBlock; k < end; ++k) {
      running += scratch[k];
      if (running > pick) {
        victim = k;
        break;
      }
    }
    // Rounding may leave the pick just past the block's end: then the last field with a vote.
    for (int k = end - 1; victim < 0 && k >= block * kBlock; --k) {
      if (scratch[k] > 0.0) victim = k;
    }
    for (int k = fields - 1; victim < 0 && k >= 0; --k) {
      if (stats_[k].numerosity > 0) victim = k;
    }
    if (fixed_votes && stats_[victim].numerosity == 0) {
      if (++respins < kMaxRespins) continue;
      for (int k = fields - 1; k >= 0; --k) {
        if (stats_[k].numerosity > 0) {
          victim = k;
          break;
        }
      }
    }
    respins = 0;
    --excess;
    --micro_;
    FieldStats& s = stats_[victim];
    --s.numerosity;
    emptied = emptied || s.numerosity == 0;
    if (fixed_votes) continue;
    const double vote = s.numerosity > 0 ? vote_of(s) : 0.0;
    block_sums[block] += vote - scratch[victim];
    scratch[victim] = vote;
  }
  if (!emptied) return;
  for (int k = fields - 1; k >= 0; --k) {
    if (stats_[k].numerosity == 0) remove_field(w, k);
  }
}

// Moves the last field into slot i and fixes the match set's indices.
void Xcsf::remove_field(XcsfWorkspace& w, int i) {
  const int last = macro_size() - 1;
  index_.touch(&w.tracker_);
  if (i != last) {
    std::copy_n(geometry_.begin() + last * geo_stride_, geo_stride_,
                geometry_.begin() + i * geo_stride_);
    std::copy_n(genome_.begin() + last * gen_stride_, gen_stride_,
                genome_.begin() + i * gen_stride_);
    std::copy_n(weights_.begin() + last * w_stride_, w_stride_, weights_.begin() + i * w_stride_);
    std::copy_n(gains_.begin() + last * v_stride_, v_stride_, gains_.begin() + i * v_stride_);
    stats_[i] = stats_[last];
    sync_box(i, &w.tracker_);
  }
  geometry_.resize(geometry_.size() - geo_stride_);
  genome_.resize(genome_.size() - gen_stride_);
  weights_.resize(weights_.size() - w_stride_);
  gains_.resize(gains_.size() - v_stride_);
  stats_.pop_back();
  std::erase(w.match_, i);
  for (int& index : w.match_) {
    if (index == last) index = i;
  }
  for (Child& c : w.children_) {
    if (c.parent == i) {
      c.parent = -1;
    } else if (c.parent == last) {
      c.parent = i;
    }
  }
}

}  // namespace xcsfarm::learners
