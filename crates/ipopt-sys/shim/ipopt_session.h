/* A reusable IPOPT application for the safe layer (`ipopt` crate).
 *
 * IPOPT's C interface (IpStdCInterface.h) creates a new IpoptApplication,
 * with its ~300 registered options, for every problem, fixes the bounds at
 * creation and rebuilds every internal structure on every solve. A session
 * keeps one application and one NLP object: a solve whose structure is that
 * of the previous one (same sizes, sparsity patterns and kinds of bounds,
 * new bound values, starting point and options) is re-optimised with
 * IPOPT's `warm_start_same_structure`, which keeps the problem's spaces,
 * the KKT matrix's sparsity conversion and the linear solver's analysis.
 *
 * The callbacks are those of the C interface. No C++ exception leaves these
 * functions: every one is caught and reported as a return code. */
#ifndef WIP_IPOPT_SESSION_H
#define WIP_IPOPT_SESSION_H

#include "IpStdCInterface.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct IpoptSessionInfo* IpoptSession;

/* The problem of one solve: sizes, bounds (n and m entries; copied into
 * IPOPT during the solve), structure counts and the callbacks. */
typedef struct IpoptSessionProblem {
  Index n;
  Index m;
  const Number* x_l;
  const Number* x_u;
  const Number* g_l;
  const Number* g_u;
  Index nele_jac;
  Index nele_hess;
  Eval_F_CB eval_f;
  Eval_G_CB eval_g;
  Eval_Grad_F_CB eval_grad_f;
  Eval_Jac_G_CB eval_jac_g;
  Eval_H_CB eval_h;
  Intermediate_CB intermediate; /* may be NULL */
} IpoptSessionProblem;

/* A new session (NULL when IPOPT could not be set up). */
IpoptSession CreateIpoptSession(void);

/* Frees a session and everything it holds. */
void FreeIpoptSession(IpoptSession session);

/* Forgets every option set so far (the next solve starts from IPOPT's defaults). */
void ClearIpoptSessionOptions(IpoptSession session);

/* Why an option was not set (checked against IPOPT's registry first, so
 * that IPOPT prints nothing about it). */
#define IPOPT_SESSION_OPTION_UNKNOWN (-1)       /* no option of that name */
#define IPOPT_SESSION_OPTION_WRONG_TYPE (-2)    /* it takes another type */
#define IPOPT_SESSION_OPTION_INVALID_VALUE (-3) /* out of its range, or not one of its values */

/* Sets one option; 1 on success, one of the codes above, or 0 when IPOPT
 * refused it for another reason. */
Int AddIpoptSessionStrOption(IpoptSession session, const char* name, const char* value);
Int AddIpoptSessionNumOption(IpoptSession session, const char* name, Number value);
Int AddIpoptSessionIntOption(IpoptSession session, const char* name, Int value);

/* Opens a file that receives IPOPT's output at `print_level`; 1 on success. */
Bool OpenIpoptSessionOutputFile(IpoptSession session, const char* file_name, Int print_level);

/* Solves `problem` from the starting point in `x` (and the multipliers in
 * `mult_g`, `mult_x_l`, `mult_x_u`, used by a warm start), writing the
 * final point, constraint values, objective and multipliers into the same
 * arrays. With `same_structure` non-zero the problem must have the previous
 * solve's structure (the caller checks it) and is re-optimised; otherwise
 * it is set up afresh. Returns IPOPT's ApplicationReturnStatus. */
int IpoptSessionSolve(IpoptSession session, const IpoptSessionProblem* problem,
                      Bool same_structure, Number* x, Number* g, Number* obj_val,
                      Number* mult_g, Number* mult_x_l, Number* mult_x_u,
                      UserDataPtr user_data);

#ifdef __cplusplus
}
#endif

#endif
