// Draws a Scene off-screen with OSMesa (Mesa's llvmpipe, a GL 4.5 core context), like MuJoCo's
// mjr_render: 4× multisampled framebuffer, resolved by a blit, read back as RGBA8 top-down.
//
// Determinism: the context is created with GALLIUM_DRIVER=llvmpipe pinned (set before the
// first context of the process; softpipe and other drivers rasterise differently) and the
// sample count is pinned to 4 (the renderer refuses to run if the driver gives another one).
// With llvmpipe the same scene gives the same pixels run after run, whatever the thread count.
//
// Threads: a Renderer owns one GL context. render() locks the Renderer's mutex, makes the
// context current on the calling thread and releases it before returning, so one Renderer may
// be shared by threads (their frames are drawn one at a time), and several Renderers draw in
// parallel (one per thread if frames must not wait on each other). Context creation costs
// ~35–140 ms, and the first frame of a size pays the shaders' JIT compilation and the
// framebuffers (~0.3 s here): create a Renderer once and reuse it, and draw one frame of the
// expected size at start-up to keep that cost out of the first request.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "render/image.hpp"
#include "render/scene.hpp"

namespace appell::render {

// The GL context or a framebuffer could not be made (not for bad input: see render()).
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Renderer {
 public:
  static constexpr int kSamples = 4;  // MSAA samples per pixel, pinned

  // Creates the OSMesa core-profile context and compiles the shaders. Throws RenderError.
  explicit Renderer(const ImageLimits& limits = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // The scene as an RGBA8 image of width × height pixels, row 0 at the top. Throws
  // std::invalid_argument naming the width or height if either is outside [1, limits];
  // RenderError if GL fails. Meshes stay uploaded while their DrawMesh is alive (keyed by
  // identity), so a scene built from the same PreparedVisual list uploads nothing new.
  Image render(const Scene& scene, int width, int height);

  // GL_RENDERER and GL_VERSION of the context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)", "4.5 (Core Profile) Mesa 22.3.6".
  const std::string& glRenderer() const;
  const std::string& glVersion() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace appell::render
