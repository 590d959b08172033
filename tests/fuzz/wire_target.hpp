// A message decoder under libFuzzer: the first input byte picks the message
// type (modulo the number of types), the rest are the wire bytes of one
// sample (encapsulation header, then CDR) as a reader receives them. The
// vendor's decoder (bridge/fuzz/wire.hpp: the backends' own type support)
// must accept or refuse them without crashing, leaking or throwing; what it
// accepts then goes through the components' input checks
// (framework/lockstep.hpp), and a message a check passes must really fit:
// the sizes the check was given, every value finite. A failure of either is
// a finding (abort, libFuzzer keeps the input).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <tuple>
#include <vector>

#include "framework/lockstep.hpp"
#include "mosaic/msg/all.hpp"
#include "wire.hpp"

namespace mosaic::fuzz {

/// Every message type, in the generated tables' order (checked at start-up).
using Messages = std::tuple<msg::Action, msg::ForwardPrediction, msg::Responsibility, msg::RewardEstimate, msg::RlCandidates,
                            msg::State, msg::TrialSummary, msg::WalkerSample, msg::WalkerTrial>;
constexpr size_t kTypes = std::tuple_size_v<Messages>;

[[noreturn]] inline void wire_finding(const std::string& what) {
  std::fprintf(stderr, "mosaic fuzz: FINDING: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

inline bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

/// The check `why` passed (empty): then the message must fit as stated.
inline void expect_fits(const std::string& why, bool fits, const char* what) {
  if (why.empty() && !fits) wire_finding(std::string(what) + ": the check passed a message that does not fit");
}

// The components' checks on each type, with the sizes of the shipped tasks
// (pendulum n = 2, walker n = 4, one action; 4 modules) and with the sizes the
// message itself claims, so that both refusals and acceptances are reached.
inline void check(const msg::State& s) {
  for (auto [n, m] : {std::pair{2, 1}, std::pair{4, 1}, std::pair{static_cast<int>(s.x.size()), static_cast<int>(s.u_prev.size())}}) {
    for (const std::string& run : {std::string("run"), s.run_id}) {
      const std::string why = state_misfit(s, run, n, m);
      const bool fits = s.run_id == run && s.x.size() == static_cast<size_t>(n) && all_finite(s.x) &&
                        (s.trial_start || (s.x_prev.size() == static_cast<size_t>(n) && s.u_prev.size() == static_cast<size_t>(m) &&
                                           all_finite(s.x_prev) && all_finite(s.u_prev) && std::isfinite(s.r_prev)));
      expect_fits(why, fits, "state_misfit");
      if (!why.empty() && fits) wire_finding("state_misfit refused a state that fits: " + why);
    }
  }
}

inline void check(const msg::Responsibility& r) {
  for (size_t k : {size_t{4}, r.responsibility.size()}) {
    const std::string why = responsibility_misfit(r, r.run_id, k);
    const bool fits = r.responsibility.size() == k && all_finite(r.responsibility);
    expect_fits(why, fits, "responsibility_misfit");
    if (!why.empty() && fits) wire_finding("responsibility_misfit refused a responsibility that fits: " + why);
  }
  expect_fits(size_or_why(r.error, 4, "error", true), r.error.empty() || r.error.size() == 4, "size_or_why(error)");
  expect_fits(finite_or_why(r.error, "error"), all_finite(r.error), "finite_or_why(error)");
}

inline void check(const msg::Action& a) {
  expect_fits(size_or_why(a.u, 1, "u"), a.u.size() == 1, "size_or_why(u)");
  expect_fits(finite_or_why(a.u, "u"), all_finite(a.u), "finite_or_why(u)");
  // The plants admit a step only inside the lock-step window (bounded memory).
  DropCounter drops("fuzz");
  const bool admitted = drops.admit("action", a.step, 0, "");
  if (admitted != (a.step < kLockstepWindow)) wire_finding("DropCounter::admit ignored the lock-step window");
}

inline void check(const msg::RlCandidates& c) {
  for (size_t k : {size_t{4}, c.td_error.size()}) {
    expect_fits(size_or_why(c.td_error, k, "td_error", true), c.td_error.empty() || c.td_error.size() == k, "size_or_why(td_error)");
    expect_fits(size_or_why(c.actions, k, "actions", true), c.actions.empty() || c.actions.size() == k, "size_or_why(actions)");
  }
  expect_fits(finite_or_why(c.td_error, "td_error"), all_finite(c.td_error), "finite_or_why(td_error)");
  expect_fits(finite_or_why(c.actions, "actions"), all_finite(c.actions), "finite_or_why(actions)");
}

inline void check(const msg::ForwardPrediction& f) {
  for (size_t n : {size_t{2}, size_t{4}, f.xdot_hat.size()}) {
    expect_fits(size_or_why(f.xdot_hat, n, "xdot_hat", true), f.xdot_hat.empty() || f.xdot_hat.size() == n, "size_or_why(xdot_hat)");
    expect_fits(size_or_why(f.input_jacobian, n, "input_jacobian", true),
                f.input_jacobian.empty() || f.input_jacobian.size() == n, "size_or_why(input_jacobian)");
  }
  expect_fits(finite_or_why(f.xdot_hat, "xdot_hat"), all_finite(f.xdot_hat), "finite_or_why(xdot_hat)");
  expect_fits(finite_or_why(f.input_jacobian, "input_jacobian"), all_finite(f.input_jacobian), "finite_or_why(input_jacobian)");
  expect_fits(finite_or_why(f.module_predictions, "module_predictions"), all_finite(f.module_predictions), "finite_or_why(module_predictions)");
}

/// The recorders' and analysis' types: no component check beyond decoding.
template <class M>
void check(const M&) {}

template <size_t I = 0>
void decode_and_check(bridge::wire::Vendor v, size_t type, const uint8_t* data, size_t size) {
  if constexpr (I < kTypes) {
    if (type != I) return decode_and_check<I + 1>(v, type, data, size);
    std::tuple_element_t<I, Messages> m;
    bool ok = false;
    try {
      ok = bridge::wire::decode(v, I, data, size, &m);
    } catch (const std::exception& e) {
      wire_finding(std::string(m.kName) + ": the decoder threw: " + e.what());
    } catch (...) {
      wire_finding(std::string(m.kName) + ": the decoder threw a non-std::exception");
    }
    if (ok) check(m);
  }
}

template <size_t I = 0>
void expect_table(const std::vector<std::string>& names) {
  if constexpr (I == 0)
    if (names.size() != kTypes) wire_finding("the vendor has " + std::to_string(names.size()) + " message types; wire_target.hpp lists " + std::to_string(kTypes));
  if constexpr (I < kTypes) {
    if (names[I] != std::tuple_element_t<I, Messages>::kName) wire_finding("message type " + names[I] + " is not the one wire_target.hpp lists");
    expect_table<I + 1>(names);
  }
}

inline int run_one(bridge::wire::Vendor v, const uint8_t* data, size_t size) {
  static const bool checked = (expect_table(bridge::wire::type_names(v)), true);
  (void)checked;
  if (size == 0) return 0;
  decode_and_check(v, data[0] % kTypes, data + 1, size - 1);
  return 0;
}

}  // namespace mosaic::fuzz
