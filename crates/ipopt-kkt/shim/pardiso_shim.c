/*
 * The three entry points that IPOPT's linear-solver loader looks up in a
 * library called "libpardiso.so" (IpPardisoSolverInterface, the Pardiso 4+
 * calling convention with DPARM). Its SONAME is this crate's own
 * (libipopt-kkt-shim.so): the Rust side loads it privately, and the ipopt
 * crate hands it to libipopt's dlopen("libpardiso.so") on the threads that
 * solve with it; no other dlopen of that name finds it.
 *
 * It holds no numerics: each call forwards to the Rust functions registered
 * by kkt_shim_register(). The Rust side registers before any IPOPT solve that
 * asks for this solver; a call before that reports Pardiso's "internal error".
 */
typedef void (*kkt_init_fn)(void *pt, const int *mtype, const int *solver,
                            int *iparm, double *dparm, int *error);
typedef void (*kkt_pardiso_fn)(void **pt, const int *maxfct, const int *mnum,
                               const int *mtype, const int *phase, const int *n,
                               const double *a, const int *ia, const int *ja,
                               const int *perm, const int *nrhs, int *iparm,
                               const int *msglvl, double *b, double *x,
                               int *error, double *dparm);

static kkt_init_fn registered_init;
static kkt_pardiso_fn registered_pardiso;

/* Pardiso's "unclassified (internal) error". */
#define KKT_SHIM_NOT_REGISTERED (-5)

void kkt_shim_register(kkt_init_fn init, kkt_pardiso_fn pardiso_fn)
{
    __atomic_store_n(&registered_init, init, __ATOMIC_RELEASE);
    __atomic_store_n(&registered_pardiso, pardiso_fn, __ATOMIC_RELEASE);
}

/* Its presence tells IPOPT to use the calling convention with DPARM. */
void pardiso_ipopt_newinterface(void) {}

void pardisoinit(void *pt, const int *mtype, const int *solver, int *iparm,
                 double *dparm, int *error)
{
    kkt_init_fn f = __atomic_load_n(&registered_init, __ATOMIC_ACQUIRE);
    if (!f) {
        *error = KKT_SHIM_NOT_REGISTERED;
        return;
    }
    f(pt, mtype, solver, iparm, dparm, error);
}

void pardiso(void **pt, const int *maxfct, const int *mnum, const int *mtype,
             const int *phase, const int *n, const double *a, const int *ia,
             const int *ja, const int *perm, const int *nrhs, int *iparm,
             const int *msglvl, double *b, double *x, int *error, double *dparm)
{
    kkt_pardiso_fn f = __atomic_load_n(&registered_pardiso, __ATOMIC_ACQUIRE);
    if (!f) {
        *error = KKT_SHIM_NOT_REGISTERED;
        return;
    }
    f(pt, maxfct, mnum, mtype, phase, n, a, ia, ja, perm, nrhs, iparm, msglvl,
      b, x, error, dparm);
}
