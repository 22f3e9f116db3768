// Waypoint and smoothing splines (in progress).
#include <gtest/gtest.h>
