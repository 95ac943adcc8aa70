#include "render/gl_context.hpp"

#include <cstdlib>

#include "render/renderer.hpp"

// Mesa 22's OSMesa keeps ~200 bytes per context it has made current (framebuffer records) until
// the process ends, after OSMesaDestroyContext. Under AddressSanitizer that is reported as a leak
// at exit and fails every program that renders; the records are Mesa's, so LeakSanitizer is told
// to ignore leaks allocated inside libOSMesa (and only those).
#if defined(LOOPSIM_SANITIZED)
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }
// Without the table of suppressions used that LeakSanitizer prints at exit: stderr stays the
// program's own (one error line, which the tests count).
extern "C" const char* __lsan_default_options() { return "print_suppressions=0"; }
#endif

namespace loopsim::render {

namespace {

const char* const kCreateError = "OSMesa could not create an OpenGL 3.3 core context: ";

std::string gl_string(GLenum name) {
  const GLubyte* s = glGetString(name);
  return s ? reinterpret_cast<const char*>(s) : "?";
}

}  // namespace

GlContext::GlContext() {
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         0,
                         OSMESA_STENCIL_BITS,
                         0,
                         OSMESA_ACCUM_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         3,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         3,
                         0};
  context_ = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!context_) {
    const char* driver = std::getenv("GALLIUM_DRIVER");
    throw RenderError(std::string(kCreateError) +
                      "OSMesaCreateContextAttribs returned no context (libOSMesa from Mesa >= 12 with a gallium "
                      "software driver, llvmpipe or softpipe, is needed; GALLIUM_DRIVER is " +
                      (driver ? std::string("'") + driver + "'" : std::string("unset")) + ")");
  }
  if (!OSMesaMakeCurrent(context_, buffer_, GL_UNSIGNED_BYTE, 4, 4)) {
    OSMesaDestroyContext(context_);
    throw RenderError(std::string(kCreateError) + "OSMesaMakeCurrent failed");
  }
  description_ = gl_string(GL_VERSION) + " | " + gl_string(GL_RENDERER);
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 33) {
    OSMesaDestroyContext(context_);
    throw RenderError(std::string(kCreateError) + "got only " + description_);
  }
  std::string missing;
#define LOOPSIM_GL_LOAD(type, name)                                                  \
  gl_.name = reinterpret_cast<type>(OSMesaGetProcAddress("gl" #name));              \
  if (!gl_.name) missing += std::string(missing.empty() ? "" : ", ") + "gl" #name;
  LOOPSIM_GL_FUNCTIONS(LOOPSIM_GL_LOAD)
#undef LOOPSIM_GL_LOAD
  if (!missing.empty()) {
    OSMesaDestroyContext(context_);
    throw RenderError(std::string(kCreateError) + description_ + " lacks " + missing);
  }
}

GlContext::~GlContext() {
  if (OSMesaGetCurrentContext() == context_) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  OSMesaDestroyContext(context_);
}

void GlContext::make_current() {
  if (OSMesaGetCurrentContext() == context_) return;
  if (!OSMesaMakeCurrent(context_, buffer_, GL_UNSIGNED_BYTE, 4, 4))
    throw RenderError("OSMesaMakeCurrent failed for the renderer's context");
}

}  // namespace loopsim::render
