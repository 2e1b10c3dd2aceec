#include "nodes/clock_responder.h"

namespace mimic::nodes {

ClockResponder::ClockResponder(Participant& participant)
    : name_(participant.options().name),
      pongs_(participant),
      pings_(participant, [this](const msg::ClockProbe& ping, int64_t receive_ns) {
        if (AnswerPing(ping, receive_ns, name_, MonotonicNs, pong_)) pongs_.Write(pong_);
      }) {}

}  // namespace mimic::nodes
