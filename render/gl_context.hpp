// An RAII OSMesa context (OpenGL 3.3 core or newer, software rasterizer) and the GL entry points
// beyond OpenGL 1.1, loaded through OSMesaGetProcAddress. Only the render/ sources include this
// header; nothing outside render/ sees GL.
#pragma once

#include <string>

#include <GL/osmesa.h>  // GL/gl.h and GL/glext.h (the PFNGL...PROC typedefs)

namespace loopsim::render {

// The entry points the renderer uses beyond GL 1.1 (libOSMesa exports GL 1.1 directly, but not
// every newer function, e.g. glGetInternalformativ, so all of these go through the loader).
#define LOOPSIM_GL_FUNCTIONS(X)                                             \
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

// One OSMesa context with a tiny default framebuffer (the renderer draws into its own FBOs).
// Creation throws RenderError: "OSMesa could not create an OpenGL 3.3 core context: ...".
class GlContext {
 public:
  GlContext();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // Makes this context current on the calling thread (a no-op when it already is).
  void make_current();
  const GlFunctions& gl() const { return gl_; }
  // "4.5 (Core Profile) Mesa 22.3.6 | llvmpipe (LLVM 15.0.6, 256 bits)"
  const std::string& description() const { return description_; }

 private:
  OSMesaContext context_ = nullptr;
  unsigned char buffer_[4 * 4 * 4] = {};  // 4×4 RGBA default framebuffer, never drawn into
  GlFunctions gl_;
  std::string description_;
};

}  // namespace loopsim::render
