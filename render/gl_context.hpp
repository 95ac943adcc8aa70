// An RAII OSMesa context (OpenGL 3.3 core or newer, software rasterizer) and the GL entry points,
// loaded through OSMesaGetProcAddress from libOSMesa opened at the first context. Only the render/
// sources include this header; nothing outside render/ sees GL.
#pragma once

#include <string>

#include <GL/osmesa.h>  // GL/gl.h and GL/glext.h (the PFNGL...PROC typedefs)

namespace loopsim::render {

// Every GL entry point the renderer uses, through OSMesaGetProcAddress: libOSMesa is loaded with
// dlopen when the first context is made (gl_context.cpp), not linked, so that a process that draws
// no frame does not pay for loading it and the LLVM it pulls in (~20 ms of CPU at every start).
// GL 1.1 functions (declared by GL/gl.h) first, typed by their declarations; then the newer ones.
#define LOOPSIM_GL_FUNCTIONS(X)                                             \
  X(decltype(&::glGetString), GetString)                                    \
  X(decltype(&::glGetIntegerv), GetIntegerv)                                \
  X(decltype(&::glGetError), GetError)                                      \
  X(decltype(&::glEnable), Enable)                                          \
  X(decltype(&::glDisable), Disable)                                        \
  X(decltype(&::glViewport), Viewport)                                      \
  X(decltype(&::glClear), Clear)                                            \
  X(decltype(&::glClearColor), ClearColor)                                  \
  X(decltype(&::glCullFace), CullFace)                                      \
  X(decltype(&::glFrontFace), FrontFace)                                    \
  X(decltype(&::glDepthFunc), DepthFunc)                                    \
  X(decltype(&::glDepthMask), DepthMask)                                    \
  X(decltype(&::glPolygonOffset), PolygonOffset)                            \
  X(decltype(&::glDrawElements), DrawElements)                              \
  X(decltype(&::glDrawBuffer), DrawBuffer)                                  \
  X(decltype(&::glReadBuffer), ReadBuffer)                                  \
  X(decltype(&::glReadPixels), ReadPixels)                                  \
  X(decltype(&::glPixelStorei), PixelStorei)                                \
  X(decltype(&::glFinish), Finish)                                          \
  X(decltype(&::glGenTextures), GenTextures)                                \
  X(decltype(&::glDeleteTextures), DeleteTextures)                          \
  X(decltype(&::glBindTexture), BindTexture)                                \
  X(decltype(&::glTexImage2D), TexImage2D)                                  \
  X(decltype(&::glTexParameteri), TexParameteri)                            \
  X(decltype(&::glTexParameterfv), TexParameterfv)                          \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                                        \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                                  \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                                        \
  X(PFNGLBUFFERDATAPROC, BufferData)                                        \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                              \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                        \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                              \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)              \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)                      \
  X(PFNGLCREATESHADERPROC, CreateShader)                                    \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                                    \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                                  \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                                      \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                            \
  X(PFNGLDELETESHADERPROC, DeleteShader)                                    \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                                  \
  X(PFNGLATTACHSHADERPROC, AttachShader)                                    \
  X(PFNGLBINDATTRIBLOCATIONPROC, BindAttribLocation)                        \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                                      \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                                    \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                          \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                                  \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                                        \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                        \
  X(PFNGLUNIFORM1IPROC, Uniform1i)                                          \
  X(PFNGLUNIFORM1FPROC, Uniform1f)                                          \
  X(PFNGLUNIFORM2FPROC, Uniform2f)                                          \
  X(PFNGLUNIFORM3FPROC, Uniform3f)                                          \
  X(PFNGLUNIFORM4FPROC, Uniform4f)                                          \
  X(PFNGLUNIFORMMATRIX3FVPROC, UniformMatrix3fv)                            \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)                            \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                                  \
  X(PFNGLBLENDFUNCSEPARATEPROC, BlendFuncSeparate)                          \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                              \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                        \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                              \
  X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)                    \
  X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer)              \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)                \
  X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer)                              \
  X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers)                            \
  X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers)                      \
  X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer)                            \
  X(PFNGLRENDERBUFFERSTORAGEPROC, RenderbufferStorage)                      \
  X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample)

struct GlFunctions {
#define LOOPSIM_GL_DECLARE(type, name) type name = nullptr;
  LOOPSIM_GL_FUNCTIONS(LOOPSIM_GL_DECLARE)
#undef LOOPSIM_GL_DECLARE
};

struct OsMesa;  // the OSMesa entry points, from libOSMesa opened at the first context (gl_context.cpp)

// One OSMesa context with a tiny default framebuffer (the renderer draws into its own FBOs).
// Creation throws RenderError: "OSMesa could not create an OpenGL 3.3 core context: ..." (also
// when libOSMesa.so.8 cannot be loaded: the Debian package libosmesa6).
// Instances: llvmpipe rasterizes with one set of threads per process copy of Mesa, shared by its
// contexts under a lock, and a context's draw waits for its own tiles there; two contexts of one
// copy drawing in two threads take turns. A context of instance k ≥ 1 is made in copy k of
// libOSMesa, loaded by dlmopen into a link-map namespace of its own, with its own rasterizer
// threads — so that drawing threads with contexts of different instances draw at once, as
// separate processes would. Copy 0 (dlopen) serves instance 0 and every instance whose copy cannot
// be loaded (and all of them under the sanitizers). Nothing is shared between copies but the
// process: a context's GL objects and entry points are its own anyway.
constexpr int kMaxGlInstances = 4;

class GlContext {
 public:
  explicit GlContext(int instance = 0);  // instance in 0 .. kMaxGlInstances − 1 (clamped)
  int instance() const { return instance_; }  // the copy of libOSMesa it was made in
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // Makes this context current on the calling thread (a no-op when it already is).
  void make_current();
  const GlFunctions& gl() const { return gl_; }
  // "4.5 (Core Profile) Mesa 22.3.6 | llvmpipe (LLVM 15.0.6, 256 bits)"
  const std::string& description() const { return description_; }

 private:
  int instance_ = 0;
  const OsMesa* os_ = nullptr;
  OSMesaContext context_ = nullptr;
  unsigned char buffer_[4 * 4 * 4] = {};  // 4×4 RGBA default framebuffer, never drawn into
  GlFunctions gl_;
  std::string description_;
};

}  // namespace loopsim::render
