/* What a test model gives the FMI frames (fmi2_frame.inc, fmi3_frame.inc):
 * every Real variable lives in r[] at its value reference, every Boolean in
 * b[] at its value reference; the model says which reals are its continuous
 * states and their derivatives, and supplies the hooks below. A model file
 * defines NR, NB, N_STATES, N_INDICATORS, STATE_VR, DER_VR and the hooks,
 * then includes the frame of the FMI version it is built for. */
#ifndef TEST_FMU_MODEL_H
#define TEST_FMU_MODEL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct Model Model;
typedef void (*model_log_fn)(Model* m, int status, const char* message);

struct Model {
  double r[256];
  int b[16];
  double time;
  int co_simulation;
  model_log_fn log; /* set by the frame */
  void* frame;      /* the frame's own data */
};

/* What an event iteration says, as the frames report it. */
typedef struct {
  int again;
  int terminate;
  int states_changed;
  int next_defined;
  double next_time;
} ModelEvent;

#endif
