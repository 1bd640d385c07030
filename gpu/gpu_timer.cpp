#include "gpu/gpu_timer.h"

#include <epoxy/gl.h>

namespace facewarp {

GpuTimer::GpuTimer() {
  glGenQueries(ring, queries_.data());
}

GpuTimer::~GpuTimer() {
  glDeleteQueries(ring, queries_.data());
}

void GpuTimer::begin() {
  // Collect every result that has arrived, oldest first, without waiting.
  for (int k = 1; k <= ring; ++k) {
    int slot = (current_ + k) % ring;
    if (!pending_[slot]) continue;
    GLint available = 0;
    glGetQueryObjectiv(queries_[slot], GL_QUERY_RESULT_AVAILABLE, &available);
    if (!available) continue;
    GLuint64 nanoseconds = 0;
    glGetQueryObjectui64v(queries_[slot], GL_QUERY_RESULT, &nanoseconds);
    last_ms_ = static_cast<double>(nanoseconds) * 1e-6;
    pending_[slot] = false;
  }
  current_ = (current_ + 1) % ring;
  // A slot still pending after a full ring is overwritten: its result is stale by now.
  glBeginQuery(GL_TIME_ELAPSED, queries_[current_]);
}

void GpuTimer::end() {
  glEndQuery(GL_TIME_ELAPSED);
  pending_[current_] = true;
}

}  // namespace facewarp
