//! \file status.hpp
//! \brief How a run ended: Status and StatusInfo (expected outcomes are a status, never an
//! exception).
#pragma once

#include <string>

namespace auvfunnel {

//! How a run ended (or that it is still running).
enum class Status {
  running,            //!< not finished yet (step-by-step use)
  finished,           //!< reached the scenario's duration
  funnel_breach,      //!< an error reached its enforced funnel (|z| >= pi/2)
  diverged,           //!< a non-finite state, weights or observer above their bounds
  singular_attitude,  //!< |cos theta| < 1e-6, J2 singular
  controller_error,   //!< a user controller threw or returned a non-finite tau
  navigation_failed   //!< the navigation filter's covariance stopped being finite or positive
};
const char* status_name(Status s);

//! The status with where and why it happened.
struct StatusInfo {
  Status status = Status::running;
  double time = 0.0;   //!< [s]
  int axis = -1;       //!< axis 0..5 involved, or -1
  double value = 0.0;  //!< the offending value (error, z, norm, cos theta)
  std::string message;
};

}  // namespace auvfunnel
