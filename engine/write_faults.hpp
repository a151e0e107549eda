#pragma once
// A test seam for the failures of a full or failing disk. Every call that writes a file of the
// study directory counts: the HDF5 calls that create, write or close an object, flush a file or
// take its image (engine/hdf5.cpp), and the system calls that create, write, sync, close and rename
// a file (engine/files.cpp). A test arms the seam so that the call numbered `at` (counted from 1
// after arming) fails the way the disk would make it fail (kError), or loses what it writes while
// reporting success (kLost: what an unchecked close or a lying device does), which the read-back of
// the written file must then catch. Disarmed, each call costs one relaxed atomic increment.

#include <cstdint>

namespace xcsfarm::engine::write_faults {

enum class Fault {
  kNone,
  kError,  // the call fails (for a close: the object is closed and the failure reported)
  kLost,   // the call's data are dropped and success reported (calls without data: no fault)
};

// Makes the write call numbered `at` (from 1) suffer `fault`, and resets the count.
void arm(std::int64_t at, Fault fault);
// No more faults; resets the count.
void disarm();
// Write calls counted since the last arm() or disarm().
std::int64_t count();

// For the writing code: counts one write call and returns the fault it suffers.
Fault next();

}  // namespace xcsfarm::engine::write_faults
