#include "ampc/studies/report/paper_settings.h"

#include <algorithm>
#include <cmath>

#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc {

namespace paper_settings_internal {

std::vector<PaperSetting> MakeSettings() {
  const std::string pid = "§IV (text after Fig. 7): K_p1, K_i1, K_d1";
  const std::string pid_outer = "§IV (text after Fig. 7): K_p2, K_i2, K_d2";
  const std::string t3_inner = "Table 3, inner loop (Q = 0.01 read as 0.01·I)";
  const std::string t3_inner_n =
      "Table 3, inner loop (Q_n = 1·I_3, R_n = 1; the lean model here has 2 states)";
  const std::string t3_outer = "Table 3, outer loop (Q = 0.1 read as 0.1·I)";
  const std::string t3_outer_n =
      "Table 3, outer loop (Q_n = 0.1·I_13 as printed, R_n = 1)";
  const std::string t5 = "Table 5 (eq. 15–16)";
  const std::string t6 = "Table 6 (Q = 0.01 read as 0.01·I)";
  const std::string t6_n = "Table 6 (Q_n = 0.1·I_9 as printed, R_n = 1)";
  const std::string t8 = "Table 8";
  const std::string matlab =
      "not printed (eq. 18, 23 name w_y, w_u, w_Δu): MATLAB's mpc defaults 1, 0, 0.1, "
      "the tool of Fig. 19";
  const std::string mpc8 =
      "not in the paper (the fixed-model baseline): AMPC/LQG's Table 8";
  const std::string mpc_matlab =
      "not in the paper (the fixed-model baseline): AMPC/LQG's, MATLAB's mpc defaults";
  std::vector<PaperSetting> s = {
      {"pid_pid", "inner.kp", {-77.306}, "inner gains kp/ki/kd", pid},
      {"pid_pid", "inner.ki", {-8.721}, "inner gains kp/ki/kd", pid},
      {"pid_pid", "inner.kd", {-28.862}, "inner gains kp/ki/kd", pid},
      {"pid_pid", "outer.kp", {0.426}, "outer gains kp/ki/kd", pid_outer},
      {"pid_pid", "outer.ki", {0.02}, "outer gains kp/ki/kd", pid_outer},
      {"pid_pid", "outer.kd", {1.319}, "outer gains kp/ki/kd", pid_outer},
      {"lqg_lqg", "inner.q", {0.01, 0.01}, "inner weights q/qi/r", t3_inner},
      {"lqg_lqg", "inner.qi", {0.8}, "inner weights q/qi/r", t3_inner},
      {"lqg_lqg", "inner.r", {1e-5}, "inner weights q/qi/r", t3_inner},
      {"lqg_lqg", "inner.qn", {1.0, 1.0}, "inner covariances qn/rn", t3_inner_n},
      {"lqg_lqg", "inner.rn", {1.0}, "inner covariances qn/rn", t3_inner_n},
      {"lqg_lqg", "outer.q", {0.1, 0.1}, "outer weights q/qi/r", t3_outer},
      {"lqg_lqg", "outer.qi", {0.8}, "outer weights q/qi/r", t3_outer},
      {"lqg_lqg", "outer.r", {0.1}, "outer weights q/qi/r", t3_outer},
      {"lqg_lqg", "outer.qn", {0.1, 0.1}, "outer covariances qn/rn", t3_outer_n},
      {"lqg_lqg", "outer.rn", {1.0}, "outer covariances qn/rn", t3_outer_n},
      {"fbl_lqg", "k", {10.0}, "gains k/α", t5},
      {"fbl_lqg", "alpha", {0.1}, "gains k/α", t5},
      {"fbl_lqg", "outer.q", {0.01, 0.01}, "outer weights q/qi/r", t6},
      {"fbl_lqg", "outer.qi", {0.6}, "outer weights q/qi/r", t6},
      {"fbl_lqg", "outer.r", {0.01}, "outer weights q/qi/r", t6},
      {"fbl_lqg", "outer.qn", {0.1, 0.1}, "outer covariances qn/rn", t6_n},
      {"fbl_lqg", "outer.rn", {1.0}, "outer covariances qn/rn", t6_n},
      {"ampc_lqg", "prediction_horizon", {10.0}, "horizons p/m", t8},
      {"ampc_lqg", "control_horizon", {2.0}, "horizons p/m", t8},
      {"ampc_lqg", "output_weight", {1.0}, "weights w_y/w_u/w_Δu", matlab},
      {"ampc_lqg", "input_weight", {0.0}, "weights w_y/w_u/w_Δu", matlab},
      {"ampc_lqg", "input_rate_weight", {0.1}, "weights w_y/w_u/w_Δu", matlab},
      {"mpc_lqg", "prediction_horizon", {10.0}, "horizons p/m", mpc8},
      {"mpc_lqg", "control_horizon", {2.0}, "horizons p/m", mpc8},
      {"mpc_lqg", "output_weight", {1.0}, "weights w_y/w_u/w_Δu", mpc_matlab},
      {"mpc_lqg", "input_weight", {0.0}, "weights w_y/w_u/w_Δu", mpc_matlab},
      {"mpc_lqg", "input_rate_weight", {0.1}, "weights w_y/w_u/w_Δu", mpc_matlab},
  };
  return s;
}

bool SamePayloadStep(const Scenario& s) {
  const std::vector<std::pair<double, double>> paper = {{0.0, 0.0}, {100.0, 0.2}};
  return s.payload.points == paper;
}

std::vector<PaperScenarioSetting> MakeScenarioSettings() {
  return {
      {"sample time Ts", "0.01 s", "Table 8",
       [](const Scenario& s) { return s.ts != 0.01; },
       [](const Scenario& s) { return NumberText(s.ts) + " s"; }},
      {"initial link angles", "−10, 10, 10, 10°", "§IV (results)",
       [](const Scenario& s) {
         return s.initial_deg != std::vector<double>{-10.0, 10.0, 10.0, 10.0};
       },
       [](const Scenario& s) { return NumberListText(s.initial_deg) + "°"; }},
      {"payload", "link 4 mass 0.2 → 0.4 kg at t = 100 s (payload 0 → 0.2 kg)",
       "§IV (results)", [](const Scenario& s) { return !SamePayloadStep(s); },
       [](const Scenario& s) {
         std::string t;
         for (const auto& [at, kg] : s.payload.points) {
           t += (t.empty() ? "" : ", ") + NumberText(at) + " s → " + NumberText(kg) +
                " kg";
         }
         return t;
       }},
  };
}

std::vector<PaperNote> MakeNotes() {
  return {
      {"pid_pid",
       {"inner.derivative_filter_s", "outer.derivative_filter_s"},
       "derivative filters",
       "not stated (an ideal derivative)",
       "§IV",
       "first-order filters, time constants (s):"},
      {"pid_pid",
       {},
       "anti-windup",
       "not stated",
       "§IV",
       "back-calculation against the torque limit"},
      {"pid_pid",
       {"outer_output_scale"},
       "outer loop output unit",
       "not stated (no units anywhere)",
       "§IV",
       "read in degrees (θ_ref = π/180 · PID_x output):"},
      {"",
       {},
       "θ_ref bound of the outer loops",
       "not stated",
       "—",
       "theta_ref_limit of each cascade (0.35 rad by default)"},
      {"lqg_lqg",
       {},
       "loop models",
       "not stated (Q_n of size 3 and 13)",
       "Table 3",
       "inner LQI on (θ, θ̇) + ∫(θ_ref − θ); outer LQI on ẍ = g θ_ref + ∫(x_ref − x)"},
      {"fbl_lqg",
       {},
       "FBL law: sign of u",
       "eq. 11: m l² θ̈ = m g l sin θ − u",
       "eq. 11–13",
       "derived from the plant's pendulum (docs/plant.md, \"Inputs and forces\"): the "
       "sign of u is the opposite"},
      {"fbl_lqg",
       {"qn", "rn"},
       "θ̇ estimate",
       "not stated",
       "§VI",
       "Kalman filter on the linear lean model:"},
      {"ampc_lqg",
       {"outer.q", "outer.qi", "outer.r"},
       "outer LQG weights",
       "not stated",
       "§VII, step 3",
       "those of LQG/LQG's outer loop:"},
      {"ampc_lqg",
       {"theta_bound", "slack_weight"},
       "output bound and slack weight ρ_ε",
       "named, no values",
       "eq. 24–25",
       "soft bound |θ| ≤ theta_bound, one slack per stage:"},
      {"ampc_lqg",
       {"state_noise", "disturbance_noise", "measurement_noise"},
       "Kalman covariances Q, R, N",
       "named, no values",
       "eq. 26",
       "the toolkit's:"},
      {"",
       {},
       "metric definitions",
       "IAE, ISE, MAE, ISCI without units, reference or MAE definition",
       "Tables 2, 4, 7, 9",
       "IAE = Σ|e|·Ts, ISE = Σe²·Ts, MAE = mean |e|, ISCI = Σu²·Ts (SI units)"},
      {"",
       {},
       "payload response",
       "judged from the figures after the mass change",
       "§IV–§VII",
       "peak |e_x| and IAE of e_x, e_θ over 20 s after each payload change, cut at the "
       "next event"},
      {"",
       {},
       "position reference",
       "not stated (shown in the figures only)",
       "Figs. 9, 12, 15, 21",
       "scenario.reference of the configuration"},
      {"",
       {},
       "sensor noise and torque limit",
       "noise added, level not stated; no torque limit stated",
       "§IV",
       "scenario.noise and scenario.torque_limit of the configuration"},
  };
}

}  // namespace paper_settings_internal

const std::vector<PaperSetting>& PaperSettings() {
  static const std::vector<PaperSetting> table = paper_settings_internal::MakeSettings();
  return table;
}

const std::vector<PaperScenarioSetting>& PaperScenarioSettings() {
  static const std::vector<PaperScenarioSetting> table =
      paper_settings_internal::MakeScenarioSettings();
  return table;
}

const std::vector<PaperNote>& PaperNotes() {
  static const std::vector<PaperNote> table = paper_settings_internal::MakeNotes();
  return table;
}

bool HasPaperSettings(const std::string& name) {
  const auto& t = PaperSettings();
  return std::any_of(t.begin(), t.end(),
                     [&](const PaperSetting& s) { return s.controller == name; });
}

ControllerSettings WithPaperSettings(const ControllerSettings& settings,
                                     const std::vector<std::string>& fields) {
  ControllerSettings out = settings;
  for (const PaperSetting& p : PaperSettings()) {
    if (p.controller != settings.name()) continue;
    if (!fields.empty() &&
        std::find(fields.begin(), fields.end(), p.field) == fields.end())
      continue;
    if (out.Spec(p.field).kind == SettingKind::kNumbers) {
      out.SetNumbers(p.field, p.value);
    } else {
      out.SetNumber(p.field, p.value.front());
    }
  }
  return out;
}

void ApplyPaperSettings(StudyConfig* config) {
  for (const std::string& name : config->controllers) {
    if (!HasPaperSettings(name)) continue;
    config->sections.insert_or_assign(name, WithPaperSettings(config->Settings(name)));
  }
}

std::string SettingValuesText(const ControllerSettings& settings,
                              const std::vector<std::string>& fields) {
  const auto last = [](const std::string& key) {
    const auto dot = key.rfind('.');
    return dot == std::string::npos ? key : key.substr(dot + 1);
  };
  std::string text;
  for (const std::string& f : fields) {
    const bool shared = std::count_if(fields.begin(), fields.end(), [&](const auto& g) {
                          return last(g) == last(f);
                        }) > 1;
    const std::string name = shared ? f : last(f);
    std::string value;
    switch (settings.Spec(f).kind) {
      case SettingKind::kNumbers:
        value = NumberListText(settings.Numbers(f));
        break;
      case SettingKind::kNumber:
      case SettingKind::kInteger:
        value = NumberText(settings.Number(f));
        break;
      case SettingKind::kFlag:
        value = settings.Flag(f) ? "true" : "false";
        break;
      case SettingKind::kText:
        value = settings.Text(f);
        break;
    }
    text += (text.empty() ? "" : ", ") + name + " " + value;
  }
  return text;
}

}  // namespace ampc
