#pragma once
// The description of a grey-box model's parameters: names, units, starting
// values, which are fixed, their bounds and optional Gaussian priors.
//
// A ParameterSet is what a user writes in the `parameters:` section of an
// identification configuration and what the estimators return with the
// estimates filled in. The estimators optimise the free parameters in
// scaled form z_j = p_j / s_j (s_j = ParameterSpec::scale, or chosen
// automatically), so parameters of very different magnitude (a motor
// inertia of 1e-2 kg m^2 next to a stiffness of 5e6 N m/rad) are equally
// well conditioned; bounds, priors and reported values are always in the
// parameter's own unit.

#include <Eigen/Core>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ilc::identification {

/// Gaussian prior N(mean, std^2) on one parameter, in the parameter's unit.
/// It enters the least-squares problem as the residual (p - mean) / std,
/// next to output residuals whitened by the output noise (see
/// OutputErrorOptions::output_noise_std).
struct GaussianPrior {
  double mean = 0.0;  ///< prior mean, parameter's unit
  double std = 0.0;   ///< prior standard deviation, parameter's unit, > 0
};

/// One parameter of a model.
struct ParameterSpec {
  /// Identifier used in configurations and reports, e.g. "k_r". Non-empty,
  /// unique within a set.
  std::string name;

  /// Unit as text, e.g. "N m/rad", "kg m^2", "1" for dimensionless.
  std::string unit;

  /// One line of meaning, e.g. "transmission stiffness".
  std::string description;

  /// Starting value (or the value of a fixed parameter), in `unit`. Finite
  /// and within [lower, upper].
  double initial = 0.0;

  /// Held at `initial` by every estimator when true.
  bool fixed = false;

  /// Bounds in `unit`; infinite means unbounded. lower <= upper.
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();

  /// Optional Gaussian prior.
  std::optional<GaussianPrior> prior;

  /// Typical magnitude used to scale the optimisation variable, in `unit`;
  /// 0 chooses automatically (|initial|, else |prior mean|, else the finite
  /// bound span, else 1). Must be >= 0 and finite.
  double scale = 0.0;

  /// Checks the conditions above; on failure writes a message naming the
  /// parameter and the violated condition, e.g.
  /// "parameter 'k_r': lower bound 5 > upper bound 3".
  bool IsValid(std::string* why) const;

  /// The scale actually used (see `scale`), always > 0.
  double EffectiveScale() const;
};

/// An ordered list of parameters. The order is the model's: index i of a
/// parameter vector is ParameterSet::at(i).
class ParameterSet {
 public:
  ParameterSet() = default;
  /// @throws std::invalid_argument on duplicate names.
  explicit ParameterSet(std::vector<ParameterSpec> specs);

  /// Appends a parameter. @throws std::invalid_argument on a duplicate name.
  void Add(ParameterSpec spec);

  int size() const { return static_cast<int>(specs_.size()); }
  const ParameterSpec& at(int i) const;
  ParameterSpec& at(int i);

  /// Index of `name`, or -1.
  int IndexOf(std::string_view name) const;

  /// The parameter called `name`.
  /// @throws std::invalid_argument naming `name` and listing the known names.
  const ParameterSpec& at(std::string_view name) const;
  ParameterSpec& at(std::string_view name);

  const std::vector<ParameterSpec>& specs() const { return specs_; }

  /// Starting values, size(). 
  Eigen::VectorXd InitialValues() const;

  /// Sets every `initial` from `values` (size()); bounds are not enforced
  /// here. @throws std::invalid_argument on a size mismatch.
  void SetInitialValues(const Eigen::Ref<const Eigen::VectorXd>& values);

  /// EffectiveScale() of every parameter, size().
  Eigen::VectorXd Scales() const;

  /// Indices of the parameters that are not fixed, in order.
  std::vector<int> FreeIndices() const;

  /// Indices of the parameters with a prior, in order.
  std::vector<int> PriorIndices() const;

  /// All parameters valid (ParameterSpec::IsValid) and names unique; on
  /// failure `why` names the first offending parameter.
  bool IsValid(std::string* why) const;

  /// @throws std::invalid_argument with IsValid's message.
  void Validate() const;

 private:
  std::vector<ParameterSpec> specs_;
};

}  // namespace ilc::identification
