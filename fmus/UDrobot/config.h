/* UDrobot plant FMU: identity, variables and instance data (see readme.md).
 *
 * The variable list is the single list of the C code; modelDescription.xml lists
 * the same names with the same value references (tests/test_fmu_build.py checks
 * it).  Every variable is a Real stored in ModelData.r[vr].
 */
#ifndef UDROBOT_CONFIG_H
#define UDROBOT_CONFIG_H

#include <stdbool.h>

#define MODEL_IDENTIFIER UDrobot
#define INSTANTIATION_TOKEN "{3d2aec6c-5d20-4592-a558-200e25544498}"

/* X(valueReference, name) */
#define MODEL_VARIABLES(X) \
    /* independent variable */ \
    X( 0, time)        \
    /* physical parameters: every key of bench/udrobot.toml [plant]; "_b" where the key is also an output name */ \
    X( 1, m)           \
    X( 2, volume)      \
    X( 3, r_com_x)     \
    X( 4, r_com_y)     \
    X( 5, r_com_z)     \
    X( 6, r_cob_x)     \
    X( 7, r_cob_y)     \
    X( 8, r_cob_z)     \
    X( 9, Ixx)         \
    X(10, Iyy)         \
    X(11, Izz)         \
    X(12, X_udot)      \
    X(13, Y_vdot)      \
    X(14, Z_wdot)      \
    X(15, K_qu)        \
    X(16, K_qv)        \
    X(17, K_qw)        \
    X(18, K_qp)        \
    X(19, K_qq)        \
    X(20, K_qr)        \
    X(21, K_lu)        \
    X(22, K_lv)        \
    X(23, K_lw)        \
    X(24, K_lp)        \
    X(25, K_lq)        \
    X(26, K_lr)        \
    X(27, alpha)       \
    X(28, x_bar)       \
    X(29, y_bar)       \
    X(30, K_f)         \
    X(31, K_r)         \
    X(32, gripper_x_b) \
    X(33, gripper_y_b) \
    X(34, gripper_z_b) \
    X(35, sensor_x)    \
    X(36, sensor_y)    \
    X(37, sensor_z)    \
    X(38, rho)         \
    X(39, g)           \
    X(40, p_atm)       \
    X(41, height)      \
    X(42, floor_depth) \
    X(43, floor_k)     \
    X(44, floor_c)     \
    X(45, skid_z)      \
    X(46, tether_k)    \
    X(47, tether_psi0) \
    X(48, tether_bias) \
    /* integrator step and initial state */ \
    X(49, h_int)       \
    X(50, x0)          \
    X(51, y0)          \
    X(52, z0)          \
    X(53, phi0)        \
    X(54, theta0)      \
    X(55, psi0)        \
    /* inputs: rotor speeds (rpm) of thrusters 1..4 */ \
    X(56, n1)          \
    X(57, n2)          \
    X(58, n3)          \
    X(59, n4)          \
    /* inputs: external disturbances set by the importer: a force in {n} at the body origin (N), a moment in {b} (N m) */ \
    X(60, F_ext_x)    \
    X(61, F_ext_y)    \
    X(62, F_ext_z)    \
    X(63, M_ext_x)    \
    X(64, M_ext_y)    \
    X(65, M_ext_z)    \
    /* inputs: the payload at the gripper */ \
    X(66, payload_m)  \
    X(67, payload_V)  \
    X(68, payload_x)  \
    X(69, payload_y)  \
    X(70, payload_z)  \
    X(71, payload_ma) \
    X(72, payload_Kq) \
    /* outputs */ \
    X(73, x)          \
    X(74, y)          \
    X(75, z)          \
    X(76, phi)        \
    X(77, theta)      \
    X(78, psi)        \
    X(79, u)          \
    X(80, v)          \
    X(81, w)          \
    X(82, p)          \
    X(83, q)          \
    X(84, r)          \
    X(85, du)         \
    X(86, dv)         \
    X(87, dw)         \
    X(88, dp)         \
    X(89, dq)         \
    X(90, dr)         \
    X(91, f_x)        \
    X(92, f_y)        \
    X(93, f_z)        \
    X(94, depth)      \
    X(95, pressure)   \
    X(96, thrust1)    \
    X(97, thrust2)    \
    X(98, thrust3)    \
    X(99, thrust4)    \
    X(100, gripper_x)  \
    X(101, gripper_y)  \
    X(102, gripper_z)  \
    X(103, contact)


typedef enum {
#define X(vr, name) vr_##name = vr,
    MODEL_VARIABLES(X)
#undef X
    N_VARIABLES
} ValueReference;

/* Value-reference ranges by causality. */
#define FIRST_PARAMETER vr_m
#define FIRST_INPUT     vr_n1
#define FIRST_DISTURBANCE vr_F_ext_x
#define FIRST_PAYLOAD   vr_payload_m
#define FIRST_OUTPUT    vr_x

#define NX 12                 /* state: eta = (x, y, z, phi, theta, psi), nu = (u, v, w, p, q, r) */
#define PITCH_LIMIT 1.5       /* rad: |theta| beyond this is refused, T(eta_2) of (2) is singular at pi/2 */
#define H_INT_MAX 1e-3        /* s: largest internal RK4 step */

/* What changes only with the parameters or the payload: computed once, not per step. */
typedef struct {
    double M[6][6];           /* M = M_RB (6) + M_A (9), vehicle and payload (kg, kg m, kg m2) */
    double Minv[6][6];        /* its inverse */
    double B[6][4];           /* B(alpha) of (15) (1, m) */
    double W;                 /* weight of vehicle and payload (N) */
    double W_rcom[3];         /* W r_com of vehicle and payload (N m) */
    double B_hull;            /* buoyancy of the submerged hull, rho V g (N) */
    double B_hull_rcob[3];    /* B_hull r_cob (N m) */
    double B_pay;             /* buoyancy of the payload (N) */
    double B_pay_r[3];        /* B_pay r_payload (N m) */
    double r_pay[3];          /* payload position in {b} (m) */
    double Kq_pay;            /* payload quadratic drag (N s2/m2) */
} Derived;

typedef struct {
    double r[N_VARIABLES];    /* every variable, by value reference */
    double x[NX];             /* the state */
    Derived derived;
    bool derivedStale;        /* the payload changed since Derived was computed */
} ModelData;

#endif
