// The options table of the per-frame optimizer (docs/physics.md §4.3, docs/method.md D18): PIP's
// values, the Δt-derived gains, and one row per [physics] key that parsing, validation and the key
// list all read. The optimizer itself: optimizer.cpp.
#include "physics/optimizer_options.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <sstream>
#include <utility>
#include <variant>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "physics/detail/problem_layout.h"

namespace mp::physics {
namespace {

constexpr double kPipDeltaTLiteral = 0.0166667;  // PIP's parameter file (docs/physics.md §4.3)

std::string format_value(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

}  // namespace

OptimizerOptions OptimizerOptions::pip_compat() {
  OptimizerOptions o;
  o.delta_t = kPipDeltaTLiteral;
  o.floor_y = -0.87;
  o.kp_angular = 2400;
  o.coeff_virtual = 0.1;
  o.kd_angular = 60;
  o.coeff_jvel = 1;
  o.coeff_jvel_root.reset();
  o.foot_prob_pin = 0.85;
  o.foot_prob_clamp = 0.84999;
  o.kp_linear = 3600;
  o.kd_linear = 60;
  o.reset_per_sequence = false;
  o.initial_velocity_from_input = false;
  o.foot_contact_probability = 0.5;
  o.global_joint_velocity = false;
  o.physics_translation = TranslationSource::kFused;
  o.offline_backward_pass = false;
  o.offline_kp_scale = 1;
  o.online_lag_frames = 0;
  return o;
}

// Gains at 30 fps (docs/physics.md §6.2; why the defaults differ from D18(b)'s literal "PIP's other
// gains"): one semi-implicit Euler step of the angle servo q̈ = kp·e − kd·q̇ maps (e, ė·Δt) by a
// matrix with determinant 1 − kd·Δt and trace 2 − kp·Δt² − kd·Δt. PIP at 60 fps has kd·Δt = 1 and
// kp·Δt² = 0.667: eigenvalues 0 and 0.333, a well-damped filter. The same gains at 30 fps give
// kd·Δt = 2 and kp·Δt² = 2.67: eigenvalues 0.33 and −3.0, i.e. divergence of the DoFs that only the
// angle PD drives (feet, hands), and the velocity servo v⁺ = (1 − kd·Δt)·v + kd·Δt·v̂ = 2v̂ − v
// never settles. Scaling kp by (Δt_PIP/Δt)² and kd by Δt_PIP/Δt keeps PIP's per-frame eigenvalues
// at any frame rate.
double OptimizerOptions::effective_delta_t() const { return delta_t ? *delta_t : 1.0 / fps; }
double OptimizerOptions::effective_kp_angular() const {
  const double ratio = kPipDeltaT / effective_delta_t();
  return kp_angular ? *kp_angular : 2400 * ratio * ratio;
}
double OptimizerOptions::effective_kd_angular() const {
  return kd_angular ? *kd_angular : 60 * kPipDeltaT / effective_delta_t();
}
double OptimizerOptions::effective_coeff_jvel_root() const {
  return coeff_jvel_root ? *coeff_jvel_root : coeff_jvel;
}
OptimizerOptions OptimizerOptions::for_offline() const {
  OptimizerOptions o = *this;
  if (offline_backward_pass) o.kp_angular = effective_kp_angular() * offline_kp_scale;
  return o;
}
double OptimizerOptions::effective_kd_linear() const {
  return kd_linear ? *kd_linear : 60 * kPipDeltaT / effective_delta_t();
}
double OptimizerOptions::effective_kp_linear() const {
  return kp_linear ? *kp_linear : effective_kd_linear() / effective_delta_t();
}
double OptimizerOptions::effective_floor_y(const CharacterModel& model) const {
  if (floor_y) return *floor_y;
  MP_CHECK(model.has_smpl_joints(), "floor_y from the rest pose needs a character model");
  return std::min(model.rest_joints()(detail::kFootJoints[0], 1),
                  model.rest_joints()(detail::kFootJoints[1], 1));
}

namespace {

// A value's rule: the check and the words of its message ("physics.<key> = <value>: <words>").
struct Rule {
  const char* words;
  bool (*holds)(double value, const OptimizerOptions& options);
};

const Rule kPositive{"must be finite and > 0",
                     [](double v, const OptimizerOptions&) { return v > 0 && std::isfinite(v); }};
// Strict convexity of the unreduced QP needs positive weights on λ and τ (docs/physics.md §4.8).
const Rule kPositiveWeight = kPositive;
const Rule kNonNegative{"must be finite and >= 0", [](double v, const OptimizerOptions&) {
                          return v >= 0 && std::isfinite(v);
                        }};
const Rule kFinite{"must be finite",
                   [](double v, const OptimizerOptions&) { return std::isfinite(v); }};
const Rule kDeltaT{"must be in (0, 0.1] s",
                   [](double v, const OptimizerOptions&) { return v > 0 && v <= 0.1; }};
const Rule kProbability{"must be in [0, 1]",
                        [](double v, const OptimizerOptions&) { return v >= 0 && v <= 1; }};
const Rule kPin{"must be in (0, 1]",
                [](double v, const OptimizerOptions&) { return v > 0 && v <= 1; }};
const Rule kBelowPin{"must be in (0, foot_prob_pin)", [](double v, const OptimizerOptions& o) {
                       return v > 0 && v < o.foot_prob_pin;
                     }};
const Rule kAtLeastOne{"must be >= 1", [](double v, const OptimizerOptions&) { return v >= 1; }};
const Rule kLag{"must be in [0, 30] frames",
                [](double v, const OptimizerOptions&) { return v >= 0 && v <= 30; }};
const Rule kAny{nullptr, nullptr};

using Options = OptimizerOptions;
using Member = std::variant<double Options::*, std::optional<double> Options::*, int Options::*,
                            bool Options::*, TranslationSource Options::*>;

// One row per [physics] key (key = field name): parsing, validation and the key list all read
// this table, in this order (validate() reports the first broken rule). Optional values, when
// set, are checked by the rule; "auto" in a config clears them.
struct Field {
  const char* key;
  Member member;
  Rule rule;
};
const Field kFields[] = {
    {"fps", &Options::fps, kPositive},
    {"delta_t", &Options::delta_t, kDeltaT},
    {"floor_y", &Options::floor_y, kFinite},
    {"kp_angular", &Options::kp_angular, kNonNegative},
    {"kd_angular", &Options::kd_angular, kNonNegative},
    {"kp_linear", &Options::kp_linear, kNonNegative},
    {"kd_linear", &Options::kd_linear, kNonNegative},
    {"coeff_jvel", &Options::coeff_jvel, kNonNegative},
    {"coeff_jvel_root", &Options::coeff_jvel_root, kNonNegative},
    {"coeff_lambda", &Options::coeff_lambda, kPositiveWeight},
    {"coeff_virtual", &Options::coeff_virtual, kPositiveWeight},
    {"coeff_tau", &Options::coeff_tau, kPositiveWeight},
    {"friction_mu", &Options::friction_mu, kPositive},
    {"support_half_side_m", &Options::support_half_side_m, kNonNegative},
    {"foot_contact_margin_m", &Options::foot_contact_margin_m, kNonNegative},
    {"foot_contact_probability", &Options::foot_contact_probability, kProbability},
    {"min_contact_height_m", &Options::min_contact_height_m, kPositive},
    {"initial_velocity_from_input", &Options::initial_velocity_from_input, kAny},
    {"nonfoot_max_slide_mps", &Options::nonfoot_max_slide_mps, kNonNegative},
    {"nonfoot_max_rise_mps", &Options::nonfoot_max_rise_mps, kNonNegative},
    {"foot_prob_pin", &Options::foot_prob_pin, kPin},
    {"foot_prob_clamp", &Options::foot_prob_clamp, kBelowPin},
    {"foot_bound_eps_mps", &Options::foot_bound_eps_mps, kNonNegative},
    {"blowup_norm", &Options::blowup_norm, kPositive},
    {"max_qp_iterations", &Options::max_qp_iterations, kAtLeastOne},
    {"reset_per_sequence", &Options::reset_per_sequence, kAny},
    {"physics_translation", &Options::physics_translation, kAny},
    {"offline_backward_pass", &Options::offline_backward_pass, kAny},
    {"offline_kp_scale", &Options::offline_kp_scale, kPositive},
    {"online_lag_frames", &Options::online_lag_frames, kLag},
    {"global_joint_velocity", &Options::global_joint_velocity, kAny},
    {"vel_scale", &Options::vel_scale, kPositive},
};

// Config and flag names of TranslationSource values.
const std::pair<const char*, TranslationSource> kTranslationSources[] = {
    {"fused", TranslationSource::kFused},
    {"physics", TranslationSource::kPhysics},
    {"refined", TranslationSource::kRefined},
};

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

// The numeric value a rule checks, or none (unset optional, bool, enum).
std::optional<double> checked_value(const OptimizerOptions& o, const Member& member) {
  return std::visit(Overloaded{[&](double Options::*m) -> std::optional<double> { return o.*m; },
                               [&](std::optional<double> Options::*m) { return o.*m; },
                               [&](int Options::*m) -> std::optional<double> { return o.*m; },
                               [](auto) -> std::optional<double> { return std::nullopt; }},
                    member);
}

// The first field that breaks its rule, and the message naming it.
const Field* first_violation(const OptimizerOptions& o, std::string& message) {
  for (const Field& field : kFields) {
    if (!field.rule.holds) continue;
    const auto value = checked_value(o, field.member);
    if (value && !field.rule.holds(*value, o)) {
      message = std::string("physics.") + field.key + " = " + format_value(*value) + ": " +
                field.rule.words;
      return &field;
    }
  }
  return nullptr;
}

void read_field(const core::Config& config, const Field& field, OptimizerOptions& o) {
  const std::string key = std::string("physics.") + field.key;
  std::visit(
      Overloaded{[&](double Options::*m) { o.*m = config.get_double(key, o.*m); },
                 [&](std::optional<double> Options::*m) {
                   // A number, or "auto" for the derived default.
                   const auto it = config.entries().find(key);
                   if (it == config.entries().end()) return;
                   if (it->second.type == core::Config::Value::Type::kString &&
                       it->second.string == "auto") {
                     (o.*m).reset();
                   } else {
                     o.*m = config.get_double(key, 0);
                   }
                 },
                 [&](int Options::*m) { o.*m = static_cast<int>(config.get_int(key, o.*m)); },
                 [&](bool Options::*m) { o.*m = config.get_bool(key, o.*m); },
                 [&](TranslationSource Options::*m) {
                   if (!config.has(key)) return;
                   const std::string name = config.get_string(key, "");
                   const auto source = translation_source_from_name(name);
                   if (!source) {
                     throw Error::bad_input(config.entries().at(key).where + ": " + key +
                                            ": unknown source; expected " +
                                            translation_source_names("'") + ", found '" + name +
                                            "'");
                   }
                   o.*m = *source;
                 }},
      field.member);
}

}  // namespace

std::optional<TranslationSource> translation_source_from_name(const std::string& name) {
  for (const auto& [source_name, source] : kTranslationSources) {
    if (name == source_name) return source;
  }
  return std::nullopt;
}

std::string translation_source_names(const std::string& quote) {
  const size_t count = std::size(kTranslationSources);
  std::string out;
  for (size_t i = 0; i < count; ++i) {
    if (i > 0) out += i + 1 == count ? " or " : ", ";
    out += quote + kTranslationSources[i].first + quote;
  }
  return out;
}

void OptimizerOptions::validate() const {
  std::string message;
  if (first_violation(*this, message)) throw Error::bad_input(message);
}

const std::vector<std::string>& OptimizerOptions::config_keys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> out{"compat"};
    for (const Field& field : kFields) out.emplace_back(field.key);
    return out;
  }();
  return keys;
}

OptimizerOptions OptimizerOptions::from_config(const core::Config& config, bool compat) {
  config.check_known_keys("physics", config_keys());
  compat = config.get_bool("physics.compat", compat);
  OptimizerOptions o = compat ? OptimizerOptions::pip_compat() : OptimizerOptions();
  for (const Field& field : kFields) read_field(config, field, o);
  std::string message;
  if (const Field* field = first_violation(o, message)) {
    // Name the config line of the offending key; a default broken by another key's value (the
    // clamp by the pin) has none.
    const auto it = config.entries().find(std::string("physics.") + field->key);
    throw Error::bad_input(it == config.entries().end() ? message
                                                        : it->second.where + ": " + message);
  }
  return o;
}

double foot_velocity_bound(double contact_probability, const OptimizerOptions& options) {
  return -std::log(std::min(contact_probability, options.foot_prob_clamp) / options.foot_prob_pin);
}

}  // namespace mp::physics
