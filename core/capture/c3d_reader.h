#pragma once
/// Reading C3D files (https://www.c3d.org) into a MarkerTrial.
///
/// What is read: the header; the parameter section at the block named by header byte 1 (never
/// assumed to be block 2) in any of the three processor types (Intel, DEC with VAX floats, MIPS
/// big-endian); POINT:USED, SCALE, RATE, UNITS, DATA_START, FRAMES, LABELS/LABELS2/..,
/// DESCRIPTIONS/..; TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD and POINT:LONG_FRAMES for trials of
/// more than 65535 frames; MANUFACTURER:COMPANY/SOFTWARE. Point samples in float or scaled int16
/// storage, analog samples skipped. A marker is not seen (NaN) when its residual word is negative
/// as a 16-bit integer (float files store the word as a float: Vicon writes 65535.0 for -1), when
/// a coordinate is NDI's BAD_FLOAT (below -3e28), and when it lies exactly at (0, 0, 0), the gap
/// mark of several writers (Vicon Workstation; counted in a warning). Coordinates are converted
/// from POINT:UNITS (mm, cm or m; mm assumed, with a warning, when absent) to metres.
///
/// Which copy wins where the header and the parameters disagree (each disagreement is a warning):
/// the header's data-start pointer (word 9) and scale (words 7-8; c3d.org's MACsample.c3d has a
/// POINT:SCALE that makes its subject 0.6 m tall, the header's gives 1.5 m), POINT:RATE over the
/// header rate, the header frame range unless it is saturated at 65535 (then TRIAL:ACTUAL_*,
/// POINT:LONG_FRAMES or POINT:FRAMES).
///
/// Robustness: every read is bounds-checked. Problems that leave the markers' meaning intact go to
/// MarkerTrial::warnings (a parameter section corrupt after the POINT group, records running past
/// the declared block count, fewer frames in the file than declared, blank or duplicate labels, no
/// parameter section at all: then labels are generated as "Point1", "Point2", ...; labels beyond
/// POINT:USED are ignored, as the standard allows). Other problems
/// throw CaptureFileError, whose message is "<source>: <section>: <problem>".

#include <cstdint>
#include <span>
#include <string>

#include "core/capture/marker_trial.h"

namespace mimic {

/// Reads the C3D file at `path`. Throws CaptureFileError when the file cannot be opened or is not
/// a readable C3D file: shorter than its header, wrong header key, parameter or data pointer past
/// the end of the file, unknown processor type, POINT:USED disagreeing with the header, fewer
/// labels than points, unknown POINT:UNITS, no usable scale or rate, an inconsistent POINT
/// parameter, or not one whole frame of data where frames are declared.
MarkerTrial ReadC3d(const std::string& path);

/// Reads a C3D file held in memory; `source` names it in messages and in MarkerTrial::source.
/// Throws as ReadC3d does. Reads only inside `bytes`.
MarkerTrial ReadC3dBuffer(std::span<const std::uint8_t> bytes, std::string source);

}  // namespace mimic
