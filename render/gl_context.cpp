#include "render/gl_context.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>
#include <type_traits>

#include <dlfcn.h>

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

const char* const kOsMesaLibrary = "libOSMesa.so.8";  // Debian 12's libosmesa6 (Mesa 22)

// The OSMesa entry points of one copy of libOSMesa (gl_context.hpp: instances), opened at its
// first context and never closed (Mesa keeps per-process state). Opening a copy costs ~20 ms of
// CPU (its LLVM's relocations), paid only by a process that makes a context there.
struct OsMesa {
  std::string error;  // why it could not be loaded; empty when it was
  decltype(&::OSMesaCreateContextAttribs) CreateContextAttribs = nullptr;
  decltype(&::OSMesaMakeCurrent) MakeCurrent = nullptr;
  decltype(&::OSMesaDestroyContext) DestroyContext = nullptr;
  decltype(&::OSMesaGetCurrentContext) GetCurrentContext = nullptr;
  decltype(&::OSMesaGetProcAddress) GetProcAddress = nullptr;

  explicit OsMesa(bool own_namespace) {
    void* lib = own_namespace ? dlmopen(LM_ID_NEWLM, kOsMesaLibrary, RTLD_NOW | RTLD_LOCAL)
                              : dlopen(kOsMesaLibrary, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
      const char* why = dlerror();
      error = std::string("cannot load ") + kOsMesaLibrary + (own_namespace ? " in a namespace of its own" : "") + " (" +
              (why ? why : "unknown error") + "; it is in the Debian package libosmesa6)";
      return;
    }
    const auto load = [&](auto& f, const char* name) {
      f = reinterpret_cast<std::remove_reference_t<decltype(f)>>(dlsym(lib, name));
      if (!f) error += std::string(error.empty() ? std::string(kOsMesaLibrary) + " lacks " : ", ") + name;
    };
    load(CreateContextAttribs, "OSMesaCreateContextAttribs");
    load(MakeCurrent, "OSMesaMakeCurrent");
    load(DestroyContext, "OSMesaDestroyContext");
    load(GetCurrentContext, "OSMesaGetCurrentContext");
    load(GetProcAddress, "OSMesaGetProcAddress");
  }
};

namespace {

const char* const kCreateError = "OSMesa could not create an OpenGL 3.3 core context: ";

// Copy k of libOSMesa, loaded on first use (thread-safe). Copy 0 is dlopen's; the others are
// dlmopen's, each in a new link-map namespace with its own Mesa, LLVM and C library.
const OsMesa& osmesa_copy(int k) {
  static std::mutex mutex;
  static std::array<std::unique_ptr<OsMesa>, kMaxGlInstances> copies;
  std::lock_guard<std::mutex> lock(mutex);
  if (!copies[k]) copies[k] = std::make_unique<OsMesa>(k > 0);
  return *copies[k];
}

// The copy a context of instance k uses: its own, or copy 0 where its own cannot be loaded (and
// always under the sanitizers, whose runtime does not follow a second C library's allocations).
const OsMesa& osmesa(int k, int* used) {
  k = std::clamp(k, 0, kMaxGlInstances - 1);
#if defined(LOOPSIM_SANITIZED)
  k = 0;
#endif
  if (k > 0)
    if (const OsMesa& own = osmesa_copy(k); own.error.empty()) {
      *used = k;
      return own;
    }
  *used = 0;
  const OsMesa& first = osmesa_copy(0);
  if (!first.error.empty()) throw RenderError(std::string(kCreateError) + first.error);
  return first;
}

}  // namespace

GlContext::GlContext(int instance) : os_(&osmesa(instance, &instance_)) {
  const OsMesa& os = *os_;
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
  context_ = os.CreateContextAttribs(attribs, nullptr);
  if (!context_) {
    const char* driver = std::getenv("GALLIUM_DRIVER");
    throw RenderError(std::string(kCreateError) +
                      "OSMesaCreateContextAttribs returned no context (libOSMesa from Mesa >= 12 with a gallium "
                      "software driver, llvmpipe or softpipe, is needed; GALLIUM_DRIVER is " +
                      (driver ? std::string("'") + driver + "'" : std::string("unset")) + ")");
  }
  if (!os.MakeCurrent(context_, buffer_, GL_UNSIGNED_BYTE, 4, 4)) {
    os.DestroyContext(context_);
    throw RenderError(std::string(kCreateError) + "OSMesaMakeCurrent failed");
  }
  std::string missing;
#define LOOPSIM_GL_LOAD(type, name)                                                  \
  gl_.name = reinterpret_cast<type>(os.GetProcAddress("gl" #name));                 \
  if (!gl_.name) missing += std::string(missing.empty() ? "" : ", ") + "gl" #name;
  LOOPSIM_GL_FUNCTIONS(LOOPSIM_GL_LOAD)
#undef LOOPSIM_GL_LOAD
  const auto gl_string = [&](GLenum name) -> std::string {
    const GLubyte* text = gl_.GetString ? gl_.GetString(name) : nullptr;
    return text ? reinterpret_cast<const char*>(text) : "?";
  };
  description_ = gl_string(GL_VERSION) + " | " + gl_string(GL_RENDERER);
  if (!missing.empty()) {
    os.DestroyContext(context_);
    throw RenderError(std::string(kCreateError) + description_ + " lacks " + missing);
  }
  GLint major = 0, minor = 0;
  gl_.GetIntegerv(GL_MAJOR_VERSION, &major);
  gl_.GetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 33) {
    os.DestroyContext(context_);
    throw RenderError(std::string(kCreateError) + "got only " + description_);
  }
}

GlContext::~GlContext() {
  const OsMesa& os = *os_;
  if (os.GetCurrentContext() == context_) os.MakeCurrent(nullptr, nullptr, 0, 0, 0);
  os.DestroyContext(context_);
}

void GlContext::make_current() {
  const OsMesa& os = *os_;
  if (os.GetCurrentContext() == context_) return;
  if (!os.MakeCurrent(context_, buffer_, GL_UNSIGNED_BYTE, 4, 4))
    throw RenderError("OSMesaMakeCurrent failed for the renderer's context");
}

}  // namespace loopsim::render
