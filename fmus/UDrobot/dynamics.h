/* The equations of motion of the UDrobot plant (dynamics.c); see readme.md for the numbered equations. */
#ifndef UDROBOT_DYNAMICS_H
#define UDROBOT_DYNAMICS_H

#include <stdbool.h>

#include "config.h"

/* What the step produces besides the state derivative. */
typedef struct {
    double thrust[4];   /* N, thrusters 1..4 */
    double contact;     /* 1 while the skid touches the floor, else 0 */
} Extra;

/* Derived quantities (M, M^-1, B(alpha), restoring terms) from the parameters and payload inputs;
 * false if M is singular. */
bool dynamics_prepare(ModelData *md);

/* dx = f(x) of (4) and (16) at the current inputs; fills extra unless NULL. */
void dynamics_derivatives(const ModelData *md, const double x[NX], double dx[NX], Extra *extra);

/* One classical RK4 step of h seconds. */
void dynamics_rk4(const ModelData *md, double x[NX], double h);

/* All outputs (eta, nu, nu', specific force, depth, pressure, thrust, gripper, contact) from md->x. */
void dynamics_outputs(ModelData *md);

#endif
