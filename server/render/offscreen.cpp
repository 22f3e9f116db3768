#include "render/offscreen.hpp"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <unordered_map>
#include <vector>

namespace appell::render {
namespace {

// libOSMesa is opened when the first Renderer is made, not linked: it brings in LLVM (for
// llvmpipe), whose loading cost every appell process about 60 ms, three times what
// `appell energy` needs for a small request, though most processes never render. Each entry
// point used in this file is a pointer of the same name here, which hides the prototype of
// <GL/gl.h> (an entry point missing from this list fails to link).
#define APPELL_OSMESA_FUNCTIONS(X) \
  X(OSMesaCreateContextAttribs) X(OSMesaDestroyContext) X(OSMesaMakeCurrent) X(glAttachShader) \
  X(glBindBuffer) X(glBindFramebuffer) X(glBindRenderbuffer) X(glBindVertexArray) X(glBlendFuncSeparate) \
  X(glBlitFramebuffer) X(glBufferData) X(glCheckFramebufferStatus) X(glClear) X(glClearColor) \
  X(glClearDepth) X(glCompileShader) X(glCreateProgram) X(glCreateShader) X(glDeleteBuffers) \
  X(glDeleteFramebuffers) X(glDeleteProgram) X(glDeleteRenderbuffers) X(glDeleteShader) \
  X(glDeleteVertexArrays) X(glDepthFunc) X(glDepthMask) X(glDisable) X(glDrawArrays) X(glEnable) \
  X(glEnableVertexAttribArray) X(glFramebufferRenderbuffer) X(glGenBuffers) X(glGenFramebuffers) \
  X(glGenRenderbuffers) X(glGenVertexArrays) X(glGetError) X(glGetIntegerv) \
  X(glGetProgramInfoLog) X(glGetProgramiv) X(glGetRenderbufferParameteriv) X(glGetShaderInfoLog) \
  X(glGetShaderiv) X(glGetString) X(glGetUniformLocation) X(glLinkProgram) X(glPixelStorei) \
  X(glReadPixels) X(glRenderbufferStorage) X(glRenderbufferStorageMultisample) X(glShaderSource) \
  X(glUniform1f) X(glUniform1i) X(glUniform3fv) X(glUniform4f) X(glUniformMatrix3fv) \
  X(glUniformMatrix4fv) X(glUseProgram) X(glVertexAttribPointer) X(glViewport)
#define APPELL_DECLARE_POINTER(name) decltype(&::name) name = nullptr;
APPELL_OSMESA_FUNCTIONS(APPELL_DECLARE_POINTER)
#undef APPELL_DECLARE_POINTER

constexpr const char* kOsMesaLibrary = "libOSMesa.so.8";  // Debian: libosmesa6

void loadOsMesa() {
  void* library = dlopen(kOsMesaLibrary, RTLD_NOW | RTLD_LOCAL);  // kept open for the process
  if (library == nullptr)
    throw RenderError(std::string("off-screen rendering needs ") + kOsMesaLibrary + " (Debian package libosmesa6): " + dlerror());
#define APPELL_LOAD_POINTER(name)                                         \
  name = reinterpret_cast<decltype(name)>(dlsym(library, #name));         \
  if (name == nullptr) {                                                  \
    dlclose(library);                                                     \
    throw RenderError(std::string(kOsMesaLibrary) + " has no " #name);   \
  }
  APPELL_OSMESA_FUNCTIONS(APPELL_LOAD_POINTER)
#undef APPELL_LOAD_POINTER
}

// Lit meshes (mode 0), unlit lines (1), footprints flattened onto z = uFootprintHeight (2),
// leaving out what lies below the floor uFloor.
const char* const kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 aPosition;
layout(location = 1) in vec3 aNormal;
uniform mat4 uModel;
uniform mat3 uNormalMatrix;
uniform mat4 uViewProjection;
uniform int uMode;
uniform float uFootprintHeight;
uniform float uFloor;
out vec3 vWorld;
out vec3 vNormal;
out float vHeight;
void main() {
  vec4 world = uModel * vec4(aPosition, 1.0);
  vHeight = world.z - uFloor;
  if (uMode == 2) world.z = uFootprintHeight;
  vWorld = world.xyz;
  vNormal = uNormalMatrix * aNormal;
  gl_Position = uViewProjection * world;
}
)";

// Lambert from a key and a fill light, a sky/ground hemisphere ambient and a little Blinn–Phong
// specular, computed in linear light and written sRGB-encoded.
const char* const kFragmentShader = R"(#version 330 core
in vec3 vWorld;
in vec3 vNormal;
in float vHeight;
uniform vec4 uColor;
uniform int uMode;
uniform vec3 uEye;
uniform vec3 uKey;
uniform vec3 uFill;
out vec4 fragColor;
void main() {
  if (uMode == 2 && vHeight < 0.0) discard;
  if (uMode != 0) { fragColor = vec4(uColor.rgb, 1.0); return; }
  vec3 n = normalize(vNormal);
  if (!gl_FrontFacing) n = -n;
  vec3 v = normalize(uEye - vWorld);
  vec3 base = pow(uColor.rgb, vec3(2.2));
  float sky = 0.5 + 0.5 * n.z;
  vec3 ambient = mix(vec3(0.07, 0.07, 0.08), vec3(0.22, 0.23, 0.25), sky);
  float key = max(dot(n, uKey), 0.0);
  float fill = max(dot(n, uFill), 0.0);
  vec3 h = normalize(uKey + v);
  float specular = key > 0.0 ? 0.22 * pow(max(dot(n, h), 0.0), 32.0) : 0.0;
  vec3 c = base * (ambient + 0.78 * key + 0.16 * fill) + vec3(specular);
  fragColor = vec4(pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)), uColor.a);
}
)";

struct GpuMesh {
  std::weak_ptr<const DrawMesh> owner;
  GLuint vao = 0, vbo = 0;
  GLsizei count = 0;
};

std::string glString(GLenum name) {
  const GLubyte* s = glGetString(name);
  return s != nullptr ? reinterpret_cast<const char*>(s) : "";
}

void checkGl(const char* where) {
  const GLenum error = glGetError();
  if (error != GL_NO_ERROR) throw RenderError(std::string("GL error ") + std::to_string(error) + " in " + where);
}

// The info log of a shader that did not compile or a program that did not link; "" if it did.
template <class GetParameter, class GetLog>
std::string failureLog(GLuint object, GLenum status, GetParameter getParameter, GetLog getLog) {
  GLint ok = 0;
  getParameter(object, status, &ok);
  if (ok) return "";
  char log[2048] = {};
  getLog(object, sizeof log, nullptr, log);
  return std::string(log) + " ";  // never empty
}

GLuint compile(GLenum type, const char* source) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  if (const std::string log = failureLog(shader, GL_COMPILE_STATUS, glGetShaderiv, glGetShaderInfoLog); !log.empty()) {
    glDeleteShader(shader);
    throw RenderError("shader does not compile: " + log);
  }
  return shader;
}

// Interleaved position, normal (6 floats per vertex) in a new VAO.
void upload(GLuint vao, GLuint vbo, const std::vector<float>& data, GLenum usage) {
  glBindVertexArray(vao);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(), usage);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<const void*>(3 * sizeof(float)));
}

}  // namespace

struct Renderer::Impl {
  ImageLimits limits;
  OSMesaContext context = nullptr;
  std::vector<unsigned char> ownBuffer = std::vector<unsigned char>(4 * 4 * 4);  // OSMesa's window (unused: we draw into FBOs)
  std::string renderer, version;
  std::mutex mutex;

  GLuint program = 0;
  GLint uModel = -1, uNormalMatrix = -1, uViewProjection = -1, uMode = -1, uFootprintHeight = -1, uColor = -1, uEye = -1,
        uKey = -1, uFill = -1, uFloor = -1;
  GLuint lineVao = 0, lineVbo = 0;
  GLuint msFbo = 0, msColor = 0, msDepth = 0, resolveFbo = 0, resolveColor = 0;
  int fboWidth = 0, fboHeight = 0;
  std::unordered_map<const DrawMesh*, GpuMesh> meshes;
  std::vector<std::uint8_t> readback;  // glReadPixels' rows, bottom-up

  void makeCurrent() {
    if (!OSMesaMakeCurrent(context, ownBuffer.data(), GL_UNSIGNED_BYTE, 4, 4))
      throw RenderError("OSMesaMakeCurrent failed");
  }
  static void release() { OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0); }

  void setup() {
    const GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader), fs = compile(GL_FRAGMENT_SHADER, kFragmentShader);
    program = glCreateProgram();
    glAttachShader(program, vs);
    glAttachShader(program, fs);
    glLinkProgram(program);
    glDeleteShader(vs);
    glDeleteShader(fs);
    if (const std::string log = failureLog(program, GL_LINK_STATUS, glGetProgramiv, glGetProgramInfoLog); !log.empty())
      throw RenderError("shaders do not link: " + log);
    uModel = glGetUniformLocation(program, "uModel");
    uNormalMatrix = glGetUniformLocation(program, "uNormalMatrix");
    uViewProjection = glGetUniformLocation(program, "uViewProjection");
    uMode = glGetUniformLocation(program, "uMode");
    uFootprintHeight = glGetUniformLocation(program, "uFootprintHeight");
    uColor = glGetUniformLocation(program, "uColor");
    uEye = glGetUniformLocation(program, "uEye");
    uKey = glGetUniformLocation(program, "uKey");
    uFill = glGetUniformLocation(program, "uFill");
    uFloor = glGetUniformLocation(program, "uFloor");
    glGenVertexArrays(1, &lineVao);
    glGenBuffers(1, &lineVbo);
    GLint maxSamples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
    if (maxSamples < kSamples)
      throw RenderError("the GL driver offers " + std::to_string(maxSamples) + " samples per pixel, the renderer needs " +
                        std::to_string(kSamples));
    checkGl("setup");
  }

  void deleteFramebuffers() {
    glDeleteFramebuffers(1, &msFbo);
    glDeleteFramebuffers(1, &resolveFbo);
    glDeleteRenderbuffers(1, &msColor);
    glDeleteRenderbuffers(1, &msDepth);
    glDeleteRenderbuffers(1, &resolveColor);
    msFbo = resolveFbo = msColor = msDepth = resolveColor = 0;
    fboWidth = fboHeight = 0;
  }

  void ensureFramebuffers(int width, int height) {
    if (width == fboWidth && height == fboHeight) return;
    deleteFramebuffers();
    glGenRenderbuffers(1, &msColor);
    glBindRenderbuffer(GL_RENDERBUFFER, msColor);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_RGBA8, width, height);
    GLint samples = 0;
    glGetRenderbufferParameteriv(GL_RENDERBUFFER, GL_RENDERBUFFER_SAMPLES, &samples);
    if (samples != kSamples)
      throw RenderError("the GL driver gave " + std::to_string(samples) + " samples per pixel instead of " +
                        std::to_string(kSamples));
    glGenRenderbuffers(1, &msDepth);
    glBindRenderbuffer(GL_RENDERBUFFER, msDepth);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, kSamples, GL_DEPTH_COMPONENT24, width, height);
    glGenFramebuffers(1, &msFbo);
    glBindFramebuffer(GL_FRAMEBUFFER, msFbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msColor);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msDepth);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw RenderError("the multisampled framebuffer is incomplete");
    glGenRenderbuffers(1, &resolveColor);
    glBindRenderbuffer(GL_RENDERBUFFER, resolveColor);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glGenFramebuffers(1, &resolveFbo);
    glBindFramebuffer(GL_FRAMEBUFFER, resolveFbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolveColor);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw RenderError("the resolve framebuffer is incomplete");
    fboWidth = width;
    fboHeight = height;
    checkGl("framebuffers");
  }

  const GpuMesh& gpuMesh(const std::shared_ptr<const DrawMesh>& mesh) {
    GpuMesh& entry = meshes[mesh.get()];
    if (entry.vao != 0 && !entry.owner.expired()) return entry;  // alive, so the address is still this mesh's
    if (entry.vao == 0) {
      glGenVertexArrays(1, &entry.vao);
      glGenBuffers(1, &entry.vbo);
    }
    std::vector<float> data;
    data.reserve(mesh->positions.size() * 6);
    for (std::size_t i = 0; i < mesh->positions.size(); ++i) {
      data.insert(data.end(), mesh->positions[i].data(), mesh->positions[i].data() + 3);
      data.insert(data.end(), mesh->normals[i].data(), mesh->normals[i].data() + 3);
    }
    upload(entry.vao, entry.vbo, data, GL_STATIC_DRAW);
    entry.owner = mesh;
    entry.count = static_cast<GLsizei>(mesh->positions.size());
    return entry;
  }

  // Meshes whose DrawMesh is gone are deleted after each frame.
  void evictDeadMeshes() {
    for (auto it = meshes.begin(); it != meshes.end();) {
      if (it->second.owner.expired()) {
        glDeleteBuffers(1, &it->second.vbo);
        glDeleteVertexArrays(1, &it->second.vao);
        it = meshes.erase(it);
      } else {
        ++it;
      }
    }
  }

  void drawObject(const SceneObject& object, int mode, const Color& color) {
    if (object.mesh == nullptr || object.mesh->positions.empty()) return;
    const GpuMesh& gpu = gpuMesh(object.mesh);
    const Eigen::Matrix4f model = object.pose.matrix().cast<float>();
    const Eigen::Matrix3f normal = object.pose.linear().inverse().transpose().cast<float>();
    glUniformMatrix4fv(uModel, 1, GL_FALSE, model.data());
    glUniformMatrix3fv(uNormalMatrix, 1, GL_FALSE, normal.data());
    glUniform1i(uMode, mode);
    glUniform4f(uColor, color.x(), color.y(), color.z(), color.w());
    glBindVertexArray(gpu.vao);
    glDrawArrays(GL_TRIANGLES, 0, gpu.count);
  }

  Image draw(const Scene& scene, int width, int height) {
    ensureFramebuffers(width, height);
    glBindFramebuffer(GL_FRAMEBUFFER, msFbo);
    glViewport(0, 0, width, height);
    glEnable(GL_MULTISAMPLE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    glClearColor(scene.background.x(), scene.background.y(), scene.background.z(), 1.0f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    glUseProgram(program);
    const Eigen::Matrix4f viewProjection =
        (scene.camera.projection(static_cast<double>(width) / height) * scene.camera.view()).cast<float>();
    glUniformMatrix4fv(uViewProjection, 1, GL_FALSE, viewProjection.data());
    const Eigen::Vector3f eye = scene.camera.eye().cast<float>(), key = scene.keyLight.cast<float>(),
                          fill = scene.fillLight.cast<float>();
    glUniform3fv(uEye, 1, eye.data());
    glUniform3fv(uKey, 1, key.data());
    glUniform3fv(uFill, 1, fill.data());
    glUniform1f(uFloor, static_cast<float>(scene.reach.floor));
    glUniform1f(uFootprintHeight, static_cast<float>(scene.reach.floor + 1e-3 * scene.reach.radius));

    // 1. The ground lines.
    if (!scene.lines.empty()) {
      std::vector<float> data;
      data.reserve(scene.lines.size() * 12);
      for (const SceneLine& line : scene.lines)
        for (const Eigen::Vector3f& p : {line.from, line.to}) data.insert(data.end(), {p.x(), p.y(), p.z(), 0.f, 0.f, 1.f});
      upload(lineVao, lineVbo, data, GL_STREAM_DRAW);
      const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
      const Eigen::Matrix3f identity3 = Eigen::Matrix3f::Identity();
      glUniformMatrix4fv(uModel, 1, GL_FALSE, identity.data());
      glUniformMatrix3fv(uNormalMatrix, 1, GL_FALSE, identity3.data());
      glUniform1i(uMode, 1);
      // Consecutive lines of one colour in one call.
      std::size_t begin = 0;
      for (std::size_t i = 1; i <= scene.lines.size(); ++i) {
        if (i < scene.lines.size() && scene.lines[i].color == scene.lines[begin].color) continue;
        const Color& c = scene.lines[begin].color;
        glUniform4f(uColor, c.x(), c.y(), c.z(), c.w());
        glDrawArrays(GL_LINES, static_cast<GLint>(2 * begin), static_cast<GLsizei>(2 * (i - begin)));
        begin = i;
      }
    }
    // 2. Footprints on the ground, one flat colour (so overlaps do not darken twice).
    if (scene.footprint) {
      const Eigen::Vector3f shade = 0.80f * scene.background;
      const Color color(shade.x(), shade.y(), shade.z(), 1.0f);
      for (const SceneObject& object : scene.objects)
        if (object.shadow && !object.overlay && object.color.w() > 0) drawObject(object, 2, color);
    }
    // 3. The robot: its opaque parts, then the translucent ones (URDF or mesh alpha below 1),
    // farthest first, blended over what is behind them without hiding one another (alpha 0: not
    // drawn); 4. overlays (frames, markers) over a cleared depth buffer.
    std::vector<const SceneObject*> translucent;
    for (const SceneObject& object : scene.objects) {
      if (object.overlay || !(object.color.w() > 0)) continue;
      if (object.color.w() < 1) translucent.push_back(&object);
      else drawObject(object, 0, object.color);
    }
    if (!translucent.empty()) {
      const Eigen::Vector3d eyeAt = scene.camera.eye();
      std::stable_sort(translucent.begin(), translucent.end(), [&](const SceneObject* a, const SceneObject* b) {
        return (a->pose.translation() - eyeAt).squaredNorm() > (b->pose.translation() - eyeAt).squaredNorm();
      });
      glEnable(GL_BLEND);
      glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);  // the image stays opaque
      glDepthMask(GL_FALSE);
      for (const SceneObject* object : translucent) drawObject(*object, 0, object->color);
      glDepthMask(GL_TRUE);
      glDisable(GL_BLEND);
    }
    if (std::any_of(scene.objects.begin(), scene.objects.end(), [](const SceneObject& o) { return o.overlay; })) {
      glClear(GL_DEPTH_BUFFER_BIT);
      for (const SceneObject& object : scene.objects)
        if (object.overlay) drawObject(object, 0, object.color);
    }

    // Resolve the samples, read back (bottom-up) and flip to top-down.
    glBindFramebuffer(GL_READ_FRAMEBUFFER, msFbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolveFbo);
    glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, resolveFbo);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    const std::size_t row = static_cast<std::size_t>(width) * 4;
    readback.resize(row * height);  // kept between frames: no fresh pages to fault in
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, readback.data());
    checkGl("render");
    glBindVertexArray(0);
    evictDeadMeshes();

    Image image;
    image.width = width;
    image.height = height;
    image.rgba.resize(row * height);
    for (int y = 0; y < height; ++y)
      std::memcpy(image.rgba.data() + y * row, readback.data() + (height - 1 - y) * row, row);
    return image;
  }
};

Renderer::Renderer(const ImageLimits& limits) : impl_(std::make_unique<Impl>()) {
  impl_->limits = limits;
  // Once per process (again after a failure): pin the rasteriser before Mesa creates its
  // screen (the first context of the process), and open libOSMesa.
  static std::once_flag loaded;
  std::call_once(loaded, [] {
    setenv("GALLIUM_DRIVER", "llvmpipe", 1);
    loadOsMesa();
  });
  const int attributes[] = {OSMESA_FORMAT,  OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0, OSMESA_ACCUM_BITS, 0,
                            OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                            OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  impl_->context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (impl_->context == nullptr) throw RenderError("OSMesa could not create a GL 3.3+ core-profile context");
  std::lock_guard lock(impl_->mutex);
  try {
    impl_->makeCurrent();
    impl_->renderer = glString(GL_RENDERER);
    impl_->version = glString(GL_VERSION);
    impl_->setup();
  } catch (...) {
    Impl::release();
    OSMesaDestroyContext(impl_->context);
    throw;
  }
  Impl::release();
}

Renderer::~Renderer() {
  std::lock_guard lock(impl_->mutex);
  if (OSMesaMakeCurrent(impl_->context, impl_->ownBuffer.data(), GL_UNSIGNED_BYTE, 4, 4)) {
    for (auto& [mesh, gpu] : impl_->meshes) {
      glDeleteBuffers(1, &gpu.vbo);
      glDeleteVertexArrays(1, &gpu.vao);
    }
    impl_->deleteFramebuffers();
    glDeleteBuffers(1, &impl_->lineVbo);
    glDeleteVertexArrays(1, &impl_->lineVao);
    glDeleteProgram(impl_->program);
    Impl::release();
  }
  OSMesaDestroyContext(impl_->context);
}

Image Renderer::render(const Scene& scene, int width, int height) {
  checkImageSize(width, height, impl_->limits);
  std::lock_guard lock(impl_->mutex);
  impl_->makeCurrent();
  try {
    Image image = impl_->draw(scene, width, height);
    Impl::release();
    return image;
  } catch (...) {
    Impl::release();
    throw;
  }
}

const std::string& Renderer::glRenderer() const { return impl_->renderer; }
const std::string& Renderer::glVersion() const { return impl_->version; }

}  // namespace appell::render
