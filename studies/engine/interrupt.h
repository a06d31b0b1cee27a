#pragma once

/// @file
/// SIGINT and SIGTERM as an orderly stop (Interrupted, InterruptHandler,
/// ThrowIfInterrupted): they live in common/interrupt.h, so that the long loops of every
/// module (core's design and condensing, file reading) poll the same flag; this header
/// keeps the studies' include path.

#include "ampc/common/interrupt.h"
