/* UDrobot plant: the 6-DOF equations of Sections 2-3 of the paper, Fossen notation, SI units.
 *
 * State x = (eta, nu): eta = (x, y, z, phi, theta, psi) in the NED pool frame {i}
 * (z is depth), nu = (u, v, w, p, q, r) in the body frame {b} at the centre of
 * buoyancy.  Equations and their numbers are in readme.md; bench/twin.py is the
 * NumPy reference implementation of the same equations.
 */
#include <math.h>
#include <string.h>

#include "dynamics.h"

/* ---------------------------------------------------------------- small linear algebra */

static void cross(const double a[3], const double b[3], double c[3]) {
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

/* Gauss-Jordan with partial pivoting; M is symmetric positive definite here. */
static bool invert6(double A[6][6], double Ainv[6][6]) {
    double a[6][12];
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) {
            a[i][j] = A[i][j];
            a[i][6 + j] = i == j;
        }
    }
    for (int c = 0; c < 6; c++) {
        int p = c;
        for (int i = c + 1; i < 6; i++) {
            if (fabs(a[i][c]) > fabs(a[p][c])) p = i;
        }
        if (!(fabs(a[p][c]) > 1e-300)) return false;
        for (int j = 0; j < 12; j++) {
            double t = a[c][j];
            a[c][j] = a[p][j];
            a[p][j] = t;
        }
        double inv = 1.0 / a[c][c];
        for (int j = 0; j < 12; j++) a[c][j] *= inv;
        for (int i = 0; i < 6; i++) {
            if (i == c || a[i][c] == 0.0) continue;
            double f = a[i][c];
            for (int j = 0; j < 12; j++) a[i][j] -= f * a[c][j];
        }
    }
    for (int i = 0; i < 6; i++) {
        for (int j = 0; j < 6; j++) Ainv[i][j] = a[i][6 + j];
    }
    return true;
}

/* ---------------------------------------------------------------- what changes only with the payload */

/* Adds a body of mass mu (kg) at rho (m, in {b}) with inertia I (kg m2, at the body origin) to M, as (6):
 * [[mu I_3, -mu S(rho)], [mu S(rho), I]]. */
static void add_body(double M[6][6], double mu, const double rho[3], double I[3][3]) {
    const double S[3][3] = {{0, -rho[2], rho[1]}, {rho[2], 0, -rho[0]}, {-rho[1], rho[0], 0}};
    for (int i = 0; i < 3; i++) {
        M[i][i] += mu;
        for (int j = 0; j < 3; j++) {
            M[i][3 + j] -= mu * S[i][j];
            M[3 + i][j] += mu * S[i][j];
            M[3 + i][3 + j] += I[i][j];
        }
    }
}

/* Inertia of a point mass mu at rho about the origin: mu (|rho|^2 I_3 - rho rho^T). */
static void point_inertia(double mu, const double rho[3], double I[3][3]) {
    double rr = rho[0] * rho[0] + rho[1] * rho[1] + rho[2] * rho[2];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) I[i][j] = mu * ((i == j) * rr - rho[i] * rho[j]);
    }
}

bool dynamics_prepare(ModelData *md) {
    const double *r = md->r;
    Derived *d = &md->derived;
    const double r_com[3] = {r[vr_r_com_x], r[vr_r_com_y], r[vr_r_com_z]};
    const double r_cob[3] = {r[vr_r_cob_x], r[vr_r_cob_y], r[vr_r_cob_z]};
    const double r_pay[3] = {r[vr_payload_x], r[vr_payload_y], r[vr_payload_z]};
    const double m_pay = r[vr_payload_m], g = r[vr_g];

    /* M_RB (6) of the vehicle: m at r_com, inertia tensor I_o = diag(Ixx, Iyy, Izz) at the body origin */
    double I_o[3][3] = {{r[vr_Ixx], 0, 0}, {0, r[vr_Iyy], 0}, {0, 0, r[vr_Izz]}};
    double I_pay[3][3];
    memset(d->M, 0, sizeof d->M);
    add_body(d->M, r[vr_m], r_com, I_o);
    /* M_A (9): C_mi rho V for translation (X_udot, Y_vdot, Z_wdot) and I_ii for rotation */
    d->M[0][0] += r[vr_X_udot];
    d->M[1][1] += r[vr_Y_vdot];
    d->M[2][2] += r[vr_Z_wdot];
    d->M[3][3] += r[vr_Ixx];
    d->M[4][4] += r[vr_Iyy];
    d->M[5][5] += r[vr_Izz];
    /* payload: a point mass (rigid body) plus its isotropic added mass, both at r_pay */
    point_inertia(m_pay + r[vr_payload_ma], r_pay, I_pay);
    add_body(d->M, m_pay + r[vr_payload_ma], r_pay, I_pay);
    if (!invert6(d->M, d->Minv)) return false;

    /* restoring forces (12)-(14): weight at the centre of mass, buoyancy at the centres of buoyancy */
    d->W = (r[vr_m] + m_pay) * g;
    d->B_hull = r[vr_rho] * r[vr_volume] * g;
    d->B_pay = r[vr_rho] * r[vr_payload_V] * g;
    for (int i = 0; i < 3; i++) {
        d->W_rcom[i] = (r[vr_m] * r_com[i] + m_pay * r_pay[i]) * g;
        d->B_hull_rcob[i] = d->B_hull * r_cob[i];
        d->B_pay_r[i] = d->B_pay * r_pay[i];
        d->r_pay[i] = r_pay[i];
    }
    d->Kq_pay = r[vr_payload_Kq];

    /* B(alpha) of (15), columns = thrusters 1..4 */
    const double sa = sin(r[vr_alpha]), ca = cos(r[vr_alpha]), xb = r[vr_x_bar], yb = r[vr_y_bar];
    const double B[6][4] = {
        {-sa, sa, sa, -sa},
        {0, 0, 0, 0},
        {ca, ca, ca, ca},
        {-ca * yb, -ca * yb, ca * yb, ca * yb},
        {ca * xb, -ca * xb, -ca * xb, ca * xb},
        {sa * yb, -sa * yb, sa * yb, -sa * yb},
    };
    memcpy(d->B, B, sizeof B);
    md->derivedStale = false;
    return true;
}

/* ---------------------------------------------------------------- equations of motion */

typedef struct {
    double sphi, cphi, sth, cth;
    double R[3][3];   /* R_I^B of (1): inertial -> body */
} Attitude;

static void attitude(const double eta2[3], Attitude *a) {
    double sphi = sin(eta2[0]), cphi = cos(eta2[0]), sth = sin(eta2[1]), cth = cos(eta2[1]);
    double spsi = sin(eta2[2]), cpsi = cos(eta2[2]);
    const double R[3][3] = {   /* (1) */
        {cpsi * cth, spsi * cth, -sth},
        {-spsi * cphi + cpsi * sth * sphi, cpsi * cphi + spsi * sth * sphi, sphi * cth},
        {spsi * sphi + cpsi * sth * cphi, -cpsi * sphi + spsi * sth * cphi, cphi * cth},
    };
    a->sphi = sphi;
    a->cphi = cphi;
    a->sth = sth;
    a->cth = cth;
    memcpy(a->R, R, sizeof R);
}

/* Submerged fraction of the hull: 0 above z = -height/2, 1 below z = +height/2, C1 smooth. */
static double submerged(double z, double height) {
    double s = z / height + 0.5;
    if (s <= 0.0) return 0.0;
    if (s >= 1.0) return 1.0;
    return s * s * (3.0 - 2.0 * s);
}

/* dx = f(x) of (4) and (16) for the current inputs; fills extra if not NULL. */
void dynamics_derivatives(const ModelData *md, const double x[NX], double dx[NX], Extra *extra) {
    const double *r = md->r;
    const Derived *d = &md->derived;
    const double *nu = x + 6, *v1 = x + 6, *w = x + 9;   /* nu_1 = (u, v, w), nu_2 = (p, q, r) */
    Attitude a;
    attitude(x + 3, &a);
    double (*R)[3] = a.R;

    /* kinematics (4): eta_1' = (R_I^B)^T nu_1, eta_2' = T(eta_2)^-1 nu_2 with T of (2) */
    for (int i = 0; i < 3; i++) dx[i] = R[0][i] * v1[0] + R[1][i] * v1[1] + R[2][i] * v1[2];
    double qr = w[1] * a.sphi + w[2] * a.cphi;
    dx[3] = w[0] + qr * a.sth / a.cth;
    dx[4] = w[1] * a.cphi - w[2] * a.sphi;
    dx[5] = qr / a.cth;

    const double e[3] = {R[0][2], R[1][2], R[2][2]};   /* the NED down axis in {b} */
    const double s = submerged(x[2], r[vr_height]);
    double tau[6], c[3];

    /* thrust F_i = K n_i |n_i| (K_f forward, K_r reverse), only under water; tau = B(alpha) F (15) */
    double F[4];
    for (int i = 0; i < 4; i++) {
        double n = r[vr_n1 + i];
        F[i] = s * (n >= 0.0 ? r[vr_K_f] : r[vr_K_r]) * n * fabs(n);
    }
    for (int j = 0; j < 6; j++) tau[j] = d->B[j][0] * F[0] + d->B[j][1] * F[1] + d->B[j][2] * F[2] + d->B[j][3] * F[3];

    /* restoring -g(R_I^B) of (12)-(14); the hull's buoyancy falls as it breaches the surface */
    double net = d->W - s * d->B_hull - d->B_pay;
    double lever[3];
    for (int i = 0; i < 3; i++) {
        tau[i] += net * e[i];
        lever[i] = d->W_rcom[i] - s * d->B_hull_rcob[i] - d->B_pay_r[i];
    }
    cross(lever, e, c);
    for (int i = 0; i < 3; i++) tau[3 + i] += c[i];

    /* external disturbances (inputs): a force F_ext in {n} at the body origin, (R_I^B) F_ext in {b},
       and a moment M_ext in {b}; zero unless the importer drives them (pool, tether, waves) */
    for (int i = 0; i < 3; i++) {
        tau[i] += R[i][0] * r[vr_F_ext_x] + R[i][1] * r[vr_F_ext_y] + R[i][2] * r[vr_F_ext_z];
        tau[3 + i] += r[vr_M_ext_x + i];
    }

    /* tether (20): tau_cable(psi), a generalized force on psi, i.e. T(eta_2)^-T (0, 0, tau_cable) in {b} */
    double cable = -r[vr_tether_k] * (x[5] - r[vr_tether_psi0]) + r[vr_tether_bias];
    tau[4] += cable * a.sphi / a.cth;
    tau[5] += cable * a.cphi / a.cth;

    /* payload drag: F = -Kq |v_p| v_p at the payload, v_p = nu_1 + nu_2 x r_pay */
    if (d->Kq_pay > 0.0) {
        double vp[3], Fp[3];
        cross(w, d->r_pay, vp);
        for (int i = 0; i < 3; i++) vp[i] += v1[i];
        double speed = sqrt(vp[0] * vp[0] + vp[1] * vp[1] + vp[2] * vp[2]);
        for (int i = 0; i < 3; i++) Fp[i] = -d->Kq_pay * speed * vp[i];
        cross(d->r_pay, Fp, c);
        for (int i = 0; i < 3; i++) {
            tau[i] += Fp[i];
            tau[3 + i] += c[i];
        }
    }

    /* floor: spring-damper on the skid point (0, 0, skid_z) that only pushes, viscous friction along the floor */
    double contact = 0.0;
    double skid = r[vr_skid_z];
    if (x[2] + skid * e[2] > r[vr_floor_depth]) {
        const double rs[3] = {0.0, 0.0, skid};
        double vs[3], vn[3], Fn[3], Fb[3];
        cross(w, rs, vs);
        for (int i = 0; i < 3; i++) vs[i] += v1[i];
        for (int i = 0; i < 3; i++) vn[i] = R[0][i] * vs[0] + R[1][i] * vs[1] + R[2][i] * vs[2];
        double normal = r[vr_floor_k] * (x[2] + skid * e[2] - r[vr_floor_depth]) + r[vr_floor_c] * vn[2];
        Fn[0] = -r[vr_floor_c] * vn[0];
        Fn[1] = -r[vr_floor_c] * vn[1];
        Fn[2] = normal > 0.0 ? -normal : 0.0;
        for (int i = 0; i < 3; i++) Fb[i] = R[i][0] * Fn[0] + R[i][1] * Fn[1] + R[i][2] * Fn[2];
        cross(rs, Fb, c);
        for (int i = 0; i < 3; i++) {
            tau[i] += Fb[i];
            tau[3 + i] += c[i];
        }
        contact = 1.0;
    }

    /* damping D(nu) nu of (11) plus the linear term */
    for (int j = 0; j < 6; j++) tau[j] -= (r[vr_K_lu + j] + r[vr_K_qu + j] * fabs(nu[j])) * nu[j];

    /* Coriolis C(nu) nu = (C_RB (7) + C_A (10)) nu = -(nu_2 x a, nu_1 x a + nu_2 x b), (a, b) = M nu */
    double ab[6];
    for (int i = 0; i < 6; i++) {
        ab[i] = 0.0;
        for (int j = 0; j < 6; j++) ab[i] += d->M[i][j] * nu[j];
    }
    double c2[3];
    cross(w, ab, c);
    cross(v1, ab, c2);
    for (int i = 0; i < 3; i++) {
        tau[i] -= c[i];
        tau[3 + i] -= c2[i];
    }
    cross(w, ab + 3, c);
    for (int i = 0; i < 3; i++) tau[3 + i] -= c[i];

    /* (16): nu' = M^-1 (B F - C nu - D nu - g + tau_cable + tau_floor + tau_payload) */
    for (int i = 0; i < 6; i++) {
        double acc = 0.0;
        for (int j = 0; j < 6; j++) acc += d->Minv[i][j] * tau[j];
        dx[6 + i] = acc;
    }

    if (extra) {
        memcpy(extra->thrust, F, sizeof F);
        extra->contact = contact;
    }
}

void dynamics_rk4(const ModelData *md, double x[NX], double h) {
    double k1[NX], k2[NX], k3[NX], k4[NX], t[NX];
    dynamics_derivatives(md, x, k1, NULL);
    for (int i = 0; i < NX; i++) t[i] = x[i] + 0.5 * h * k1[i];
    dynamics_derivatives(md, t, k2, NULL);
    for (int i = 0; i < NX; i++) t[i] = x[i] + 0.5 * h * k2[i];
    dynamics_derivatives(md, t, k3, NULL);
    for (int i = 0; i < NX; i++) t[i] = x[i] + h * k3[i];
    dynamics_derivatives(md, t, k4, NULL);
    for (int i = 0; i < NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* ---------------------------------------------------------------- outputs */

void dynamics_outputs(ModelData *md) {
    double *r = md->r;
    const double *x = md->x, *v1 = x + 6, *w = x + 9;
    double dx[NX], c[3];
    Extra extra;
    dynamics_derivatives(md, x, dx, &extra);
    Attitude a;
    attitude(x + 3, &a);
    double (*R)[3] = a.R;
    const double e[3] = {R[0][2], R[1][2], R[2][2]};

    for (int i = 0; i < NX; i++) r[vr_x + i] = x[i];        /* eta, nu */
    for (int i = 0; i < 6; i++) r[vr_du + i] = dx[6 + i];    /* nu' */
    /* specific force at the body origin: a - g = nu_1' + nu_2 x nu_1 - g e */
    cross(w, v1, c);
    for (int i = 0; i < 3; i++) r[vr_f_x + i] = dx[6 + i] + c[i] - r[vr_g] * e[i];
    /* depth sensor port */
    double depth = x[2] + e[0] * r[vr_sensor_x] + e[1] * r[vr_sensor_y] + e[2] * r[vr_sensor_z];
    r[vr_depth] = depth;
    r[vr_pressure] = r[vr_p_atm] + r[vr_rho] * r[vr_g] * (depth > 0.0 ? depth : 0.0);
    for (int i = 0; i < 4; i++) r[vr_thrust1 + i] = extra.thrust[i];
    /* gripper in {i}: eta_1 + (R_I^B)^T r_gripper */
    const double rg[3] = {r[vr_gripper_x_b], r[vr_gripper_y_b], r[vr_gripper_z_b]};
    for (int i = 0; i < 3; i++) r[vr_gripper_x + i] = x[i] + R[0][i] * rg[0] + R[1][i] * rg[1] + R[2][i] * rg[2];
    r[vr_contact] = extra.contact;
}
