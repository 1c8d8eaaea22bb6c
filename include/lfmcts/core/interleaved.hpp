#pragma once
/// @file interleaved.hpp
/// Many stepped searches run interleaved, their evaluations sent to one evaluator in batches.
///
/// A network evaluates a batch of states for much less than the states one at a time (the
/// lanefree network: 5.4 us at batch 1, 2.4 us per row at batch 241; docs/nn.md). A single
/// search asks for one evaluation at a time, but a caller that runs many independent searches
/// at once (every vehicle of a simulator step, every game of a self-play batch) can gather
/// their requests. Interleaved does that over Search's stepped form (Search::start, step):
///
///   1. every search that is not done runs on until it needs an answer (SearchStep);
///   2. the expansions that wait are sent to the prior evaluator in one call (or in calls of
///      at most `max_batch` rows), and likewise the leaves that wait for a value;
///   3. the answers go back to their searches, and the round repeats until every search is done.
///
/// Each search then builds the tree its own unbatched run() builds, bit for bit, provided the
/// evaluator answers a row the same whatever else is in its batch (a kernel whose result for a
/// row does not depend on the batch's other rows). The order of the rounds and of the rows in
/// a batch is the order in which the searches were added, so a run is deterministic.
///
/// The evaluators are callables:
///
///   void priors(std::span<const ExpansionRequest<State>> requests, std::span<float> out);
///       out is row-major, requests.size() x the action count: row i takes request i's priors,
///       one per action (as a prior provider's out); or
///   void priors(requests, std::span<const std::size_t> searches, std::span<float> out);
///       the same, told which search (add() order) each request comes from, for an evaluator
///       that needs the search's own domain;
///   void values(std::span<const LeafRequest<State>> leaves, std::span<double> out);
///       out[i] takes leaf i's value (as a leaf evaluator's return value); only for searches
///       started with LeafValues::caller.
///
/// Not thread-safe; one Interleaved per thread, over searches that no other thread touches.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "search.hpp"

namespace lfmcts {

/// A leaf that waits for its value, as Interleaved hands it to a value evaluator.
template <class State>
struct LeafRequest {
  const State& state;  ///< the leaf's state
  std::uint32_t node;  ///< its id in its search's tree
  std::size_t search;  ///< which search (Interleaved's order of add())
};

/// The value evaluator of a run whose searches evaluate their own leaves (LeafValues::domain).
struct NoLeafValues {
  template <class State>
  void operator()(std::span<const LeafRequest<State>>, std::span<double>) const {
    throw std::logic_error(
        "lfmcts::Interleaved::run: a search asked for a leaf value (it was started with "
        "LeafValues::caller), but run() was given no value evaluator");
  }
};

/// What an Interleaved run did: its rounds, and the batches and rows it sent.
struct InterleavedStats {
  std::uint64_t rounds = 0;         ///< rounds of step() over the searches not yet done
  std::uint64_t prior_batches = 0;  ///< calls of the prior evaluator
  std::uint64_t prior_rows = 0;     ///< expansions evaluated
  std::uint64_t value_batches = 0;  ///< calls of the value evaluator
  std::uint64_t value_rows = 0;     ///< leaves evaluated
  std::size_t widest_batch = 0;     ///< the most rows in one call
};

/// Runs stepped searches of Search<D, P, Rng> interleaved (see the file comment).
template <class D, class P = Uct, class Rng = DefaultRng>
class Interleaved {
 public:
  using SearchType = Search<D, P, Rng>;
  using State = typename D::State;

  /// `max_batch` bounds the rows of one evaluator call (0: no bound; every waiting search of a
  /// round in one call).
  explicit Interleaved(std::size_t max_batch = 0) : max_batch_(max_batch) {}

  /// Adds a search that has been started (Search::start or start_resume), with its domain and
  /// engine. The three must outlive run(), and nobody else may touch them until it returns.
  void add(SearchType& search, const D& domain, Rng& rng) {
    jobs_.push_back(Job{&search, &domain, &rng});
  }
  /// Forgets the searches (keeps the buffers' capacity).
  void clear() noexcept { jobs_.clear(); }
  std::size_t size() const noexcept { return jobs_.size(); }

  /// Steps every search to done, sending the evaluations in batches. Each search's result is
  /// then its result(). What an evaluator or a search throws ends the run (the searches that
  /// had not finished are then over: start them again).
  template <class PriorBatch, class ValueBatch = NoLeafValues>
  const InterleavedStats& run(PriorBatch&& priors, ValueBatch&& values = {}) {
    stats_ = {};
    active_.clear();
    for (std::size_t i = 0; i < jobs_.size(); ++i) active_.push_back(i);
    std::size_t width = 0;  // the action count, the same for every search of a run
    while (!active_.empty()) {
      ++stats_.rounds;
      want_priors_.clear();
      want_values_.clear();
      std::size_t kept = 0;
      for (const std::size_t i : active_) {
        const Job& job = jobs_[i];
        const SearchStep need = job.search->step(*job.domain, *job.rng);
        if (need == SearchStep::done) continue;
        active_[kept++] = i;
        (need == SearchStep::need_priors ? want_priors_ : want_values_).push_back(i);
      }
      active_.resize(kept);
      for (std::size_t begin = 0; begin < want_priors_.size();) {
        const std::size_t end = batch_end(begin, want_priors_.size());
        requests_.clear();
        for (std::size_t k = begin; k < end; ++k) {
          SearchType& search = *jobs_[want_priors_[k]].search;
          const std::size_t w = search.prior_output().size();
          if (width == 0) width = w;
          if (w != width)
            throw std::invalid_argument(
                "lfmcts::Interleaved::run: search " + std::to_string(want_priors_[k]) + " has " +
                std::to_string(w) + " actions and an earlier one " + std::to_string(width) +
                "; allowed one action count for all the searches of a run");
          requests_.push_back(search.pending_expansion());
        }
        prior_rows_.assign(requests_.size() * width, 0.0f);
        const std::span<const ExpansionRequest<State>> rows(requests_);
        const std::span<const std::size_t> which(want_priors_.data() + begin, end - begin);
        if constexpr (std::is_invocable_v<PriorBatch&, std::span<const ExpansionRequest<State>>,
                                          std::span<const std::size_t>, std::span<float>>)
          priors(rows, which, std::span<float>(prior_rows_));
        else
          priors(rows, std::span<float>(prior_rows_));
        for (std::size_t k = begin; k < end; ++k) {
          const std::span<float> out = jobs_[want_priors_[k]].search->prior_output();
          const float* row = prior_rows_.data() + (k - begin) * width;
          std::copy(row, row + width, out.begin());
        }
        count(stats_.prior_batches, stats_.prior_rows, end - begin);
        begin = end;
      }
      for (std::size_t begin = 0; begin < want_values_.size();) {
        const std::size_t end = batch_end(begin, want_values_.size());
        leaves_.clear();
        for (std::size_t k = begin; k < end; ++k) {
          const SearchType& search = *jobs_[want_values_[k]].search;
          leaves_.push_back(LeafRequest<State>{search.pending_leaf(), search.pending_leaf_node(),
                                               want_values_[k]});
        }
        value_rows_.assign(leaves_.size(), 0.0);
        values(std::span<const LeafRequest<State>>(leaves_), std::span<double>(value_rows_));
        for (std::size_t k = begin; k < end; ++k)
          jobs_[want_values_[k]].search->set_leaf_value(value_rows_[k - begin]);
        count(stats_.value_batches, stats_.value_rows, end - begin);
        begin = end;
      }
    }
    return stats_;
  }

  const InterleavedStats& stats() const noexcept { return stats_; }

 private:
  struct Job {
    SearchType* search;
    const D* domain;
    Rng* rng;
  };

  std::size_t batch_end(std::size_t begin, std::size_t size) const {
    return max_batch_ == 0 ? size : std::min(size, begin + max_batch_);
  }
  void count(std::uint64_t& batches, std::uint64_t& rows, std::size_t n) {
    ++batches;
    rows += n;
    stats_.widest_batch = std::max(stats_.widest_batch, n);
  }

  std::size_t max_batch_;
  std::vector<Job> jobs_;
  std::vector<std::size_t> active_, want_priors_, want_values_;
  std::vector<ExpansionRequest<State>> requests_;
  std::vector<LeafRequest<State>> leaves_;
  std::vector<float> prior_rows_;
  std::vector<double> value_rows_;
  InterleavedStats stats_{};
};

}  // namespace lfmcts
