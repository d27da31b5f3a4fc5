// A reusable IPOPT application: see ipopt_session.h.
#include "ipopt_session.h"

#include "IpIpoptApplication.hpp"
#include "IpRegOptions.hpp"
#include "IpTNLP.hpp"

#include <cstring>
#include <set>
#include <string>

// No `using namespace Ipopt`: the C header declares the same return-code
// enumerations in the global namespace.
using Ipopt::IpoptApplication;
using Ipopt::SmartPtr;

namespace {

// Forwards IPOPT's questions to the C callbacks of the current solve. One
// object lives as long as its session: re-optimising needs the same NLP.
class SessionTnlp : public Ipopt::TNLP {
 public:
  // The current solve's problem and arrays (set before every solve).
  const IpoptSessionProblem* problem = nullptr;
  Number* x = nullptr;
  Number* g = nullptr;
  Number* obj_val = nullptr;
  Number* mult_g = nullptr;
  Number* mult_x_l = nullptr;
  Number* mult_x_u = nullptr;
  UserDataPtr user_data = nullptr;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = problem->n;
    m = problem->m;
    nnz_jac_g = problem->nele_jac;
    nnz_h_lag = problem->nele_hess;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    std::memcpy(x_l, problem->x_l, sizeof(Number) * n);
    std::memcpy(x_u, problem->x_u, sizeof(Number) * n);
    if (m > 0) {
      std::memcpy(g_l, problem->g_l, sizeof(Number) * m);
      std::memcpy(g_u, problem->g_u, sizeof(Number) * m);
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x_out, bool init_z, Number* z_l,
                          Number* z_u, Index m, bool init_lambda, Number* lambda) override {
    if (init_x) std::memcpy(x_out, x, sizeof(Number) * n);
    if (init_z) {
      if (mult_x_l == nullptr || mult_x_u == nullptr) return false;
      std::memcpy(z_l, mult_x_l, sizeof(Number) * n);
      std::memcpy(z_u, mult_x_u, sizeof(Number) * n);
    }
    if (init_lambda) {
      if (m > 0 && mult_g == nullptr) return false;
      if (m > 0) std::memcpy(lambda, mult_g, sizeof(Number) * m);
    }
    return true;
  }

  bool eval_f(Index n, const Number* xv, bool new_x, Number& obj_value) override {
    return problem->eval_f(n, const_cast<Number*>(xv), new_x, &obj_value, user_data) != 0;
  }

  bool eval_grad_f(Index n, const Number* xv, bool new_x, Number* grad_f) override {
    return problem->eval_grad_f(n, const_cast<Number*>(xv), new_x, grad_f, user_data) != 0;
  }

  bool eval_g(Index n, const Number* xv, bool new_x, Index m, Number* gv) override {
    if (problem->eval_g == nullptr) return m == 0;
    return problem->eval_g(n, const_cast<Number*>(xv), new_x, m, gv, user_data) != 0;
  }

  bool eval_jac_g(Index n, const Number* xv, bool new_x, Index m, Index nele_jac, Index* i_row,
                  Index* j_col, Number* values) override {
    if (problem->eval_jac_g == nullptr) return nele_jac == 0;
    return problem->eval_jac_g(n, const_cast<Number*>(xv), new_x, m, nele_jac, i_row, j_col,
                               values, user_data) != 0;
  }

  bool eval_h(Index n, const Number* xv, bool new_x, Number obj_factor, Index m,
              const Number* lambda, bool new_lambda, Index nele_hess, Index* i_row, Index* j_col,
              Number* values) override {
    if (problem->eval_h == nullptr) return false;
    return problem->eval_h(n, const_cast<Number*>(xv), new_x, obj_factor, m,
                           const_cast<Number*>(lambda), new_lambda, nele_hess, i_row, j_col,
                           values, user_data) != 0;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* xv, const Number* z_l,
                         const Number* z_u, Index m, const Number* gv, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    std::memcpy(x, xv, sizeof(Number) * n);
    if (mult_x_l != nullptr) std::memcpy(mult_x_l, z_l, sizeof(Number) * n);
    if (mult_x_u != nullptr) std::memcpy(mult_x_u, z_u, sizeof(Number) * n);
    if (m > 0 && g != nullptr) std::memcpy(g, gv, sizeof(Number) * m);
    if (m > 0 && mult_g != nullptr) std::memcpy(mult_g, lambda, sizeof(Number) * m);
    if (obj_val != nullptr) *obj_val = obj_value;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value, Number inf_pr,
                             Number inf_du, Number mu, Number d_norm, Number regularization_size,
                             Number alpha_du, Number alpha_pr, Index ls_trials,
                             const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    if (problem->intermediate == nullptr) return true;
    return problem->intermediate(static_cast<Index>(mode), iter, obj_value, inf_pr, inf_du, mu,
                                 d_norm, regularization_size, alpha_du, alpha_pr, ls_trials,
                                 user_data) != 0;
  }
};

}  // namespace

struct IpoptSessionInfo {
  SmartPtr<IpoptApplication> app;
  SmartPtr<SessionTnlp> tnlp;
  // Whether `tnlp` went through an optimisation (re-optimising needs one).
  bool optimised = false;
  // Output files already attached (IPOPT refuses a second journal of a name).
  std::set<std::string> output_files;
};

namespace {

// `body()`, or `on_exception` when it throws: no C++ exception may leave a
// function of the C interface.
template <class R, class F>
R NoThrow(R on_exception, F body) {
  try {
    return body();
  } catch (...) {
    return on_exception;
  }
}

// Checks an option against IPOPT's registry before it is set: IPOPT's own
// setters print their complaint, and the option's whole description, to
// the console before the caller can say anything. Returns 1 when the
// setting is valid, else the IPOPT_SESSION_OPTION_* code of the reason.
template <class Valid>
Int CheckOption(IpoptSession session, const char* name, Ipopt::RegisteredOptionType type,
                Valid valid) {
  SmartPtr<const Ipopt::RegisteredOption> option = session->app->RegOptions()->GetOption(name);
  if (Ipopt::IsNull(option)) return IPOPT_SESSION_OPTION_UNKNOWN;
  if (option->Type() != type) return IPOPT_SESSION_OPTION_WRONG_TYPE;
  if (!valid(*option)) return IPOPT_SESSION_OPTION_INVALID_VALUE;
  return 1;
}

// Sets an option with `set` once CheckOption accepted it; 0 when IPOPT still
// refuses it (or throws).
template <class Valid, class Set>
Int SetChecked(IpoptSession session, const char* name, Ipopt::RegisteredOptionType type,
               Valid valid, Set set) {
  return NoThrow<Int>(0, [&]() -> Int {
    Int checked = CheckOption(session, name, type, valid);
    if (checked != 1) return checked;
    return set(*session->app->Options()) ? 1 : 0;
  });
}

}  // namespace

extern "C" {

IpoptSession CreateIpoptSession(void) {
  return NoThrow<IpoptSession>(nullptr, [] {
    IpoptSession s = new IpoptSessionInfo;
    s->app = new IpoptApplication();
    s->app->RethrowNonIpoptException(false);
    s->tnlp = new SessionTnlp();
    return s;
  });
}

void FreeIpoptSession(IpoptSession session) {
  try {
    delete session;
  } catch (...) {
  }
}

void ClearIpoptSessionOptions(IpoptSession session) {
  try {
    session->app->Options()->clear();
  } catch (...) {
  }
}

Int AddIpoptSessionStrOption(IpoptSession session, const char* name, const char* value) {
  return SetChecked(
      session, name, Ipopt::OT_String,
      [&](const Ipopt::RegisteredOption& o) { return o.IsValidStringSetting(value); },
      [&](Ipopt::OptionsList& l) { return l.SetStringValue(name, value); });
}

Int AddIpoptSessionNumOption(IpoptSession session, const char* name, Number value) {
  return SetChecked(
      session, name, Ipopt::OT_Number,
      [&](const Ipopt::RegisteredOption& o) { return o.IsValidNumberSetting(value); },
      [&](Ipopt::OptionsList& l) { return l.SetNumericValue(name, value); });
}

Int AddIpoptSessionIntOption(IpoptSession session, const char* name, Int value) {
  return SetChecked(
      session, name, Ipopt::OT_Integer,
      [&](const Ipopt::RegisteredOption& o) { return o.IsValidIntegerSetting(value); },
      [&](Ipopt::OptionsList& l) { return l.SetIntegerValue(name, value); });
}

Bool OpenIpoptSessionOutputFile(IpoptSession session, const char* file_name, Int print_level) {
  return NoThrow<Bool>(0, [&]() -> Bool {
    std::string name(file_name);
    if (session->output_files.count(name) > 0) return 1;
    if (!session->app->OpenOutputFile(name, static_cast<Ipopt::EJournalLevel>(print_level))) return 0;
    session->output_files.insert(name);
    return 1;
  });
}

int IpoptSessionSolve(IpoptSession session, const IpoptSessionProblem* problem,
                      Bool same_structure, Number* x, Number* g, Number* obj_val, Number* mult_g,
                      Number* mult_x_l, Number* mult_x_u, UserDataPtr user_data) {
  try {
    if (problem == nullptr || x == nullptr || problem->n < 1 || problem->m < 0 ||
        problem->x_l == nullptr || problem->x_u == nullptr ||
        (problem->m > 0 && (problem->g_l == nullptr || problem->g_u == nullptr)) ||
        problem->eval_f == nullptr || problem->eval_grad_f == nullptr) {
      return ::Invalid_Problem_Definition;
    }
    SessionTnlp& t = *session->tnlp;
    t.problem = problem;
    t.x = x;
    t.g = g;
    t.obj_val = obj_val;
    t.mult_g = mult_g;
    t.mult_x_l = mult_x_l;
    t.mult_x_u = mult_x_u;
    t.user_data = user_data;
    bool reuse = same_structure != 0 && session->optimised;
    if (!session->app->Options()->SetStringValue("warm_start_same_structure",
                                                 reuse ? "yes" : "no")) {
      return ::Invalid_Option;
    }
    Ipopt::ApplicationReturnStatus status = session->app->Initialize();
    if (status != Ipopt::Solve_Succeeded) return static_cast<int>(status);
    SmartPtr<Ipopt::TNLP> tnlp = Ipopt::GetRawPtr(session->tnlp);
    status = reuse ? session->app->ReOptimizeTNLP(tnlp) : session->app->OptimizeTNLP(tnlp);
    // Codes above -10 come from a run of the algorithm, which set up the
    // structures a re-optimisation reuses; after the others, start afresh.
    session->optimised = static_cast<int>(status) > -10;
    return static_cast<int>(status);
  } catch (...) {
    session->optimised = false;
    return ::Unrecoverable_Exception;
  }
}

}  // extern "C"
