#include "ampc/identification/lpv_yaml_internal.h"

#include <yaml-cpp/yaml.h>

namespace ampc::internal {
namespace {

void EmitMatrix(YAML::Emitter& e, const Eigen::MatrixXd& m) {
  e << YAML::BeginSeq;
  for (int i = 0; i < m.rows(); ++i) {
    e << YAML::Flow << YAML::BeginSeq;
    for (int j = 0; j < m.cols(); ++j) e << m(i, j);
    e << YAML::EndSeq;
  }
  e << YAML::EndSeq;
}

void EmitVector(YAML::Emitter& e, const Eigen::VectorXd& v) {
  e << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < v.size(); ++i) e << v(i);
  e << YAML::EndSeq;
}

void EmitModel(YAML::Emitter& e, const StateSpace& m) {
  e << YAML::BeginMap;
  e << YAML::Key << "A" << YAML::Value;
  EmitMatrix(e, m.A);
  e << YAML::Key << "B" << YAML::Value;
  EmitMatrix(e, m.B);
  e << YAML::Key << "C" << YAML::Value;
  EmitMatrix(e, m.C);
  e << YAML::Key << "D" << YAML::Value;
  EmitMatrix(e, m.D);
  e << YAML::EndMap;
}

void EmitStrings(YAML::Emitter& e, const std::vector<std::string>& v) {
  e << YAML::Flow << YAML::BeginSeq;
  for (const std::string& s : v) e << s;
  e << YAML::EndSeq;
}

}  // namespace

void WriteIdentifiedLpvYaml(std::ostream& out, const LpvIdentificationResult& result,
                            const LogData& log) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::BeginMap;
  e << YAML::Key << "source" << YAML::Value << "identified";
  e << YAML::Key << "log" << YAML::Value << log.file;
  e << YAML::Key << "scheduling" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << result.model.parameter_name();
  e << YAML::Key << "unit" << YAML::Value << "kg";
  e << YAML::Key << "column" << YAML::Value << log.schedule_name;
  e << YAML::Key << "grid" << YAML::Value << YAML::Flow << result.model.grid();
  e << YAML::EndMap;
  e << YAML::Key << "ts" << YAML::Value << result.model.ts();
  e << YAML::Key << "inputs" << YAML::Value;
  EmitStrings(e, log.input_names);
  e << YAML::Key << "outputs" << YAML::Value;
  EmitStrings(e, log.output_names);
  e << YAML::Key << "structure" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "kind" << YAML::Value << "armax_observer_canonical";
  e << YAML::Key << "order" << YAML::Value << result.fit_settings.order;
  e << YAML::Key << "predictor" << YAML::Value << to_string(result.fit_settings.form);
  e << YAML::EndMap;
  e << YAML::Key << "points" << YAML::Value << YAML::BeginSeq;
  for (const IdentifiedPoint& p : result.points) {
    e << YAML::BeginMap;
    e << YAML::Key << "rho" << YAML::Value << p.rho;
    e << YAML::Key << "discrete" << YAML::Value;
    EmitModel(e, p.discrete);
    e << YAML::Key << "continuous" << YAML::Value;
    if (p.continuous.ok) {
      EmitModel(e, p.continuous.model);
    } else {
      e << YAML::Null;
      e << YAML::Key << "continuous_unavailable" << YAML::Value << p.continuous.reason;
    }
    e << YAML::Key << "operating_point" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "x" << YAML::Value;
    EmitVector(e, Eigen::VectorXd::Zero(p.discrete.nx()));
    e << YAML::Key << "u" << YAML::Value;
    EmitVector(e, Eigen::VectorXd::Zero(p.discrete.nu()));
    e << YAML::EndMap;
    e << YAML::Key << "fit" << YAML::Value;
    if (!p.fit) {
      e << YAML::BeginMap << YAML::Key << "identified" << YAML::Value << false
        << YAML::Key << "note" << YAML::Value
        << "interpolated linearly in rho between identified points" << YAML::EndMap;
    } else {
      const LocalModelFit& f = *p.fit;
      e << YAML::BeginMap;
      e << YAML::Key << "identified" << YAML::Value << true;
      e << YAML::Key << "segments" << YAML::Value << p.segments;
      e << YAML::Key << "samples" << YAML::Value << f.samples;
      e << YAML::Key << "parameters" << YAML::Value << f.parameters;
      e << YAML::Key << "K" << YAML::Value;
      EmitMatrix(e, f.K);
      e << YAML::Key << "outputs" << YAML::Value << YAML::BeginSeq;
      for (std::size_t o = 0; o < f.outputs.size(); ++o) {
        const OutputFit& of = f.outputs[o];
        e << YAML::BeginMap;
        e << YAML::Key << "name" << YAML::Value << log.output_names.at(o);
        e << YAML::Key << "residual_rms" << YAML::Value << of.residual_rms;
        e << YAML::Key << "fit_percent" << YAML::Value << of.fit_percent;
        e << YAML::Key << "initial_cost" << YAML::Value << of.initial_cost;
        e << YAML::Key << "final_cost" << YAML::Value << of.final_cost;
        e << YAML::Key << "iterations" << YAML::Value << of.iterations;
        e << YAML::Key << "termination" << YAML::Value << of.termination;
        e << YAML::Key << "a" << YAML::Value;
        EmitVector(e, of.a);
        e << YAML::Key << "b" << YAML::Value;
        EmitMatrix(e, of.b);
        e << YAML::Key << "k" << YAML::Value;
        EmitVector(e, of.k);
        e << YAML::Key << "std" << YAML::Value;
        if (of.covariance_available) {
          e << YAML::BeginMap << YAML::Key << "a" << YAML::Value;
          EmitVector(e, of.a_std);
          e << YAML::Key << "b" << YAML::Value;
          EmitMatrix(e, of.b_std);
          if (of.k_std.size() > 0) {
            e << YAML::Key << "k" << YAML::Value;
            EmitVector(e, of.k_std);
          }
          e << YAML::EndMap;
        } else {
          e << YAML::Null;
        }
        e << YAML::EndMap;
      }
      e << YAML::EndSeq;
      e << YAML::EndMap;
    }
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::EndMap;
  out << e.c_str() << "\n";
}

}  // namespace ampc::internal
