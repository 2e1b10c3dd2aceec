// mimic-render: DB's motion as a video. DB (MuJoCo 2.2) at the converted joint angles of a trial,
// with the measured and the predicted markers, or a recording's robot beside its performer,
// rendered offscreen (EGL or OSMesa, loaded at run time) and encoded to H.264 MP4 by ffmpeg.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <GL/glext.h>
#include <dlfcn.h>
#include <fcntl.h>
#include <mujoco/mujoco.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <thread>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/capture/capture_file.h"
#include "core/convert/convert.h"
#include "core/kinematics/forward_kinematics.h"
#include "core/model/performer_model.h"
#include "sim/mujoco_model.h"
#include "sim/planning/joint_clip.h"
#include "tools/record_fidelity.h"

extern char** environ;

namespace {

constexpr const char* kUsage = R"(usage: mimic-render --model MODEL.yaml --trial TRIAL.c3d|.trc[:FIRST-LAST] --joints JOINTS.csv
                    --out VIDEO.mp4 [options]
       mimic-render --recording RUN.mrec --out VIDEO.mp4 [options]

Renders DB (sim/db/db.urdf in MuJoCo 2.2, offscreen through EGL or OSMesa) and writes an H.264 MP4
through ffmpeg, atomically (a temporary file beside VIDEO.mp4, renamed when complete; nothing is left on
failure).

With --joints: DB at the joint angles of a joint trajectory CSV (mimic-convert's output for the
trial), with the trial's measured markers (spheres coloured by their residual: green 0, yellow half
of --residual-scale-mm, red beyond it) and the markers the performer model predicts at the CSV's
angles and root pose (small blue spheres). FIRST-LAST: the trial's frames to render (the file's
numbering; default all the CSV has).

With --recording: DB at the plant's measured angles (mimic/plant_state, right) beside DB at the
performer's estimated angles (mimic/body_pose, left, orange), on the recording's clock: the
difference is the robot's tracking error and delay.

  --model FILE       performer model (mimic-calibrate)
  --trial FILE[:A-B] the C3D or TRC trial the CSV was converted from
  --joints FILE      joint trajectory CSV (frame,time,rx,ry,rz,dx,dy,dz,<DB's 30 joints>)
  --recording FILE   a recording of mimic-record with mimic/body_pose and mimic/plant_state
  --out FILE         the video (.mp4)
  --duration S       with --recording: its first S seconds (default: all)
  --width W          pixels (default 640, at least 640)
  --height H         pixels (default 480, at least 480)
  --fps F            video frame rate (default: the trial's rate when at most 60 Hz, else 30; 30 for
                     a recording); the clip plays in real time, each video frame showing the
                     trial frame nearest in time
  --camera VIEW      front (default), back, left, right, iso, or AZIMUTH,ELEVATION in degrees
                     (MuJoCo's free camera: azimuth 180 looks at DB's front)
  --layout L         overlay (default): the markers on DB, the performer's pelvis on DB's;
                     side: the performer's skeleton and markers moving in the capture volume,
                     beside DB
  --residual-scale-mm MM
                     the residual coloured red (default 30)
  --up auto|+x|-x|+y|-y|+z|-z
                     the trial's up axis, as given to mimic-convert (default auto)
  --shadows          the key light casts shadows (a second pass: slower)
  --samples N        multisampling, N samples per pixel (default 0: none; 4 smooths the edges
                     at about twice the render time)
  --raster-threads N Mesa's software rasteriser (llvmpipe) threads, LP_NUM_THREADS (default: its
                     value in the environment, else 0: the render thread rasterises itself, which
                     on a loaded host renders faster than handing each frame to threads); a GPU
                     ignores it
  --backend B        the offscreen GL: auto (default: EGL when MuJoCo renders in its context, a
                     GPU's or Mesa's software device, tried in a child process; else OSMesa),
                     egl or osmesa (Mesa's off-screen library, libosmesa6)
  --preset P         x264's speed preset (default ultrafast; veryfast and slower presets make
                     smaller files at more CPU per frame)
  -h, --help         this text

Prints the GL used, the frames written, the render rate with the time of each step per frame
(scene, GL draw, rasterisation, pixel read-back), the overall rate including encoding, and the CPU
time per frame of the render and of ffmpeg. Exit status: 0 the video was written; 1 bad input, no offscreen
GL or no ffmpeg; 2 bad usage.
)";

/// A failure the user can act on; the message names the file, column, flag or program.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

volatile sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

// MuJoCo reports a GL failure through mju_error, which must not return: say what was tried, leave.
std::string g_partial_path;  // the encoder's temporary file while one is open
pid_t g_ffmpeg_pid = -1;
std::string g_gl_backend = "none yet";  // the render's offscreen GL
std::string g_gl_tried;                 // "EGL: why" of a backend that failed before it
void OnMujocoError(const char* msg) {
  std::fprintf(stderr, "mimic-render: MuJoCo: %s (offscreen GL: %s%s%s)\n", msg, g_gl_backend.c_str(),
               g_gl_tried.empty() ? "" : "; tried first: ", g_gl_tried.c_str());
  if (g_ffmpeg_pid > 0) ::kill(g_ffmpeg_pid, SIGKILL);
  if (!g_partial_path.empty()) ::unlink(g_partial_path.c_str());
  std::_Exit(1);
}

// ---------------------------------------------------------------------------------------------
// offscreen GL

/// No offscreen GL context from a backend; the message says what failed and how to fix it.
class GlUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An OpenGL context current on this thread, without a window, made through a GL library loaded
/// at run time: a missing library is a message, not a loader failure, and the process holds one GL
/// library only (MuJoCo's GL loader takes its functions from the GL library it finds loaded).
class GlContext {
 public:
  virtual ~GlContext() {
    if (lib_) ::dlclose(lib_);
  }
  /// "EGL" or "OSMesa".
  virtual const char* backend() const = 0;
  /// Which of the backend's displays gave the context ("" when it has one only).
  virtual std::string where() const { return ""; }
  /// A GL function of the context (glReadPixels, ...); nullptr when there is none.
  virtual void* Proc(const char* name) const = 0;

 protected:
  /// Loads the first of `names` that loads; throws GlUnavailable naming `backend` and `install`.
  void Load(const char* backend, std::initializer_list<const char*> names, const std::string& install) {
    std::string errors;
    for (const char* so : names) {
      lib_ = ::dlopen(so, RTLD_NOW | RTLD_LOCAL);
      if (lib_) return;
      const char* e = ::dlerror();
      errors += std::string(errors.empty() ? "" : "; ") + (e ? e : so);
    }
    throw GlUnavailable(std::string(backend) + ": " + *names.begin() + " cannot be loaded (" + errors + "): " + install);
  }
  /// A function of the loaded library; throws GlUnavailable when absent.
  template <typename F>
  F Symbol(const char* backend, const char* name) const {
    void* f = ::dlsym(lib_, name);
    if (!f) throw GlUnavailable(std::string(backend) + ": the library has no " + name);
    return reinterpret_cast<F>(f);
  }
  void* lib_ = nullptr;
};

/// Mesa's off-screen library (libOSMesa, gallium llvmpipe: software, LP_NUM_THREADS rasteriser
/// threads, as --raster-threads sets it), rendering into memory.
class OsMesaGl : public GlContext {
 public:
  OsMesaGl(int width, int height) : buffer_(static_cast<size_t>(width) * height * 4) {
    Load("OSMesa", {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"},
         "install Mesa's off-screen library (apt-get install libosmesa6)");
    auto create = Symbol<OSMesaContext (*)(GLenum, GLint, GLint, GLint, OSMesaContext)>("OSMesa", "OSMesaCreateContextExt");
    auto make_current = Symbol<GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei)>("OSMesa", "OSMesaMakeCurrent");
    destroy_ = Symbol<void (*)(OSMesaContext)>("OSMesa", "OSMesaDestroyContext");
    proc_ = Symbol<OSMESAproc (*)(const char*)>("OSMesa", "OSMesaGetProcAddress");
    ctx_ = create(OSMESA_RGBA, 24, 8, 0, nullptr);
    if (!ctx_) throw GlUnavailable("OSMesa: OSMesaCreateContextExt could not create a context");
    if (!make_current(ctx_, buffer_.data(), GL_UNSIGNED_BYTE, width, height)) {
      destroy_(ctx_);
      ctx_ = nullptr;
      throw GlUnavailable("OSMesa: OSMesaMakeCurrent could not make its context current at " + std::to_string(width) + "x" +
                          std::to_string(height));
    }
  }
  ~OsMesaGl() override {
    if (ctx_) destroy_(ctx_);
  }
  const char* backend() const override { return "OSMesa"; }
  void* Proc(const char* name) const override { return reinterpret_cast<void*>(proc_(name)); }

 private:
  std::vector<unsigned char> buffer_;  // the default framebuffer (MuJoCo renders into its own)
  OSMesaContext ctx_ = nullptr;
  void (*destroy_)(OSMesaContext) = nullptr;
  OSMESAproc (*proc_)(const char*) = nullptr;
};

/// EGL without a display server: each EGL device (EGL_EXT_platform_device: a GPU's, or Mesa's
/// software device), then Mesa's surfaceless platform; a desktop OpenGL (compatibility) context,
/// current without a surface where EGL_KHR_surfaceless_context allows, else on a pbuffer.
class EglGl : public GlContext {
 public:
  EglGl(int width, int height) {
    Load("EGL", {"libEGL.so.1", "libEGL.so"}, "install EGL (apt-get install libegl1 libegl-mesa0, or the GPU's driver)");
    get_proc_ = Symbol<void* (*)(const char*)>("EGL", "eglGetProcAddress");
    get_error_ = Symbol<EGLint (*)()>("EGL", "eglGetError");
    query_string_ = Symbol<const char* (*)(EGLDisplay, EGLint)>("EGL", "eglQueryString");
    initialize_ = Symbol<EGLBoolean (*)(EGLDisplay, EGLint*, EGLint*)>("EGL", "eglInitialize");
    terminate_ = Symbol<EGLBoolean (*)(EGLDisplay)>("EGL", "eglTerminate");
    bind_api_ = Symbol<EGLBoolean (*)(EGLenum)>("EGL", "eglBindAPI");
    choose_config_ = Symbol<EGLBoolean (*)(EGLDisplay, const EGLint*, EGLConfig*, EGLint, EGLint*)>("EGL", "eglChooseConfig");
    create_context_ = Symbol<EGLContext (*)(EGLDisplay, EGLConfig, EGLContext, const EGLint*)>("EGL", "eglCreateContext");
    destroy_context_ = Symbol<EGLBoolean (*)(EGLDisplay, EGLContext)>("EGL", "eglDestroyContext");
    create_pbuffer_ = Symbol<EGLSurface (*)(EGLDisplay, EGLConfig, const EGLint*)>("EGL", "eglCreatePbufferSurface");
    destroy_surface_ = Symbol<EGLBoolean (*)(EGLDisplay, EGLSurface)>("EGL", "eglDestroySurface");
    make_current_ = Symbol<EGLBoolean (*)(EGLDisplay, EGLSurface, EGLSurface, EGLContext)>("EGL", "eglMakeCurrent");

    const char* client = query_string_(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    const std::string extensions = client ? client : "";
    auto has = [&](const std::string& list, const char* ext) { return (" " + list + " ").find(std::string(" ") + ext + " ") != std::string::npos; };
    auto platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(get_proc_("eglGetPlatformDisplayEXT"));
    std::vector<std::string> why;
    if (!platform_display) {
      why.push_back("no eglGetPlatformDisplayEXT (EGL_EXT_platform_base)");
    } else {
      // the devices
      auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(get_proc_("eglQueryDevicesEXT"));
      if (has(extensions, "EGL_EXT_platform_device") && query_devices) {
        EGLDeviceEXT devices[16];
        EGLint n = 0;
        if (!query_devices(16, devices, &n) || n == 0) why.push_back("no EGL device (eglQueryDevicesEXT)");
        for (EGLint i = 0; i < n && !ctx_; ++i) {
          Try(platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr), "device " + std::to_string(i), width, height, why, has);
        }
      } else {
        why.push_back("no EGL_EXT_platform_device");
      }
      // the surfaceless platform
      if (!ctx_ && has(extensions, "EGL_MESA_platform_surfaceless")) {
        Try(platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), "surfaceless platform", width, height,
            why, has);
      } else if (!ctx_) {
        why.push_back("no EGL_MESA_platform_surfaceless");
      }
    }
    if (!ctx_) {
      std::string text;
      for (const std::string& w : why) text += (text.empty() ? "" : "; ") + w;
      throw GlUnavailable("EGL: no context: " + text);
    }
  }
  ~EglGl() override {
    make_current_(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (surface_ != EGL_NO_SURFACE) destroy_surface_(display_, surface_);
    destroy_context_(display_, ctx_);
    terminate_(display_);
  }
  const char* backend() const override { return "EGL"; }
  std::string where() const override { return where_; }
  void* Proc(const char* name) const override { return get_proc_(name); }

 private:
  template <typename Has>
  void Try(EGLDisplay display, const std::string& what, int width, int height, std::vector<std::string>& why, const Has& has) {
    auto fail = [&](const std::string& step) {
      char code[16];
      std::snprintf(code, sizeof(code), "0x%04x", get_error_());
      why.push_back(what + ": " + step + " failed (EGL error " + code + ")");
    };
    if (display == EGL_NO_DISPLAY) return fail("eglGetPlatformDisplayEXT");
    EGLint major = 0, minor = 0;
    if (!initialize_(display, &major, &minor)) return fail("eglInitialize");
    if (!bind_api_(EGL_OPENGL_API)) {
      fail("eglBindAPI(EGL_OPENGL_API)");
      terminate_(display);
      return;
    }
    const EGLint attributes[] = {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8, EGL_DEPTH_SIZE, 24,
                                 EGL_STENCIL_SIZE, 8, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint configs = 0;
    if (!choose_config_(display, attributes, &config, 1, &configs) || configs < 1) {
      fail("eglChooseConfig (8-bit RGBA, 24-bit depth, desktop OpenGL, pbuffer)");
      terminate_(display);
      return;
    }
    // MuJoCo 2.2 draws with the fixed-function pipeline: a compatibility context (EGL's default)
    EGLContext ctx = create_context_(display, config, EGL_NO_CONTEXT, nullptr);
    if (ctx == EGL_NO_CONTEXT) {
      fail("eglCreateContext (desktop OpenGL)");
      terminate_(display);
      return;
    }
    const char* display_ext = query_string_(display, EGL_EXTENSIONS);
    EGLSurface surface = EGL_NO_SURFACE;
    if (!has(display_ext ? display_ext : "", "EGL_KHR_surfaceless_context")) {
      const EGLint size[] = {EGL_WIDTH, width, EGL_HEIGHT, height, EGL_NONE};
      surface = create_pbuffer_(display, config, size);
      if (surface == EGL_NO_SURFACE) {
        fail("eglCreatePbufferSurface");
        destroy_context_(display, ctx);
        terminate_(display);
        return;
      }
    }
    if (!make_current_(display, surface, surface, ctx)) {
      fail("eglMakeCurrent");
      if (surface != EGL_NO_SURFACE) destroy_surface_(display, surface);
      destroy_context_(display, ctx);
      terminate_(display);
      return;
    }
    display_ = display;
    surface_ = surface;
    ctx_ = ctx;
    where_ = what;
  }

  std::string where_;  // "device N" or "surfaceless platform"
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLSurface surface_ = EGL_NO_SURFACE;
  EGLContext ctx_ = EGL_NO_CONTEXT;
  void* (*get_proc_)(const char*) = nullptr;
  EGLint (*get_error_)() = nullptr;
  const char* (*query_string_)(EGLDisplay, EGLint) = nullptr;
  EGLBoolean (*initialize_)(EGLDisplay, EGLint*, EGLint*) = nullptr;
  EGLBoolean (*terminate_)(EGLDisplay) = nullptr;
  EGLBoolean (*bind_api_)(EGLenum) = nullptr;
  EGLBoolean (*choose_config_)(EGLDisplay, const EGLint*, EGLConfig*, EGLint, EGLint*) = nullptr;
  EGLContext (*create_context_)(EGLDisplay, EGLConfig, EGLContext, const EGLint*) = nullptr;
  EGLBoolean (*destroy_context_)(EGLDisplay, EGLContext) = nullptr;
  EGLSurface (*create_pbuffer_)(EGLDisplay, EGLConfig, const EGLint*) = nullptr;
  EGLBoolean (*destroy_surface_)(EGLDisplay, EGLSurface) = nullptr;
  EGLBoolean (*make_current_)(EGLDisplay, EGLSurface, EGLSurface, EGLContext) = nullptr;
};

/// The offscreen GL backends (--backend).
enum class Backend { kAuto, kEgl, kOsMesa };

std::unique_ptr<GlContext> MakeGl(Backend backend, int width, int height) {
  if (backend == Backend::kEgl) return std::make_unique<EglGl>(width, height);
  return std::make_unique<OsMesaGl>(width, height);
}

// the probe's pipe to its parent (in the probe's process)
int g_probe_fd = -1;
void ProbeWrite(const std::string& text) {
  for (size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(g_probe_fd, text.data() + done, text.size() - done);
    if (n <= 0) break;
    done += static_cast<size_t>(n);
  }
}
void OnProbeMujocoError(const char* msg) {
  ProbeWrite(std::string("MuJoCo: ") + msg);
  std::_Exit(1);
}

/// Whether `backend` gives a context that MuJoCo's renderer works in for `m` (its offscreen
/// framebuffer included), tried in a child process, so that a failure leaves no GL library loaded
/// in this one: "" when it does, else why not.
std::string ProbeGl(Backend backend, const mjModel* m, int width, int height) {
  int fds[2];
  if (::pipe(fds) != 0) return std::string("cannot create a pipe for the probe: ") + std::strerror(errno);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return std::string("cannot fork the probe: ") + std::strerror(errno);
  }
  if (pid == 0) {
    ::close(fds[0]);
    g_probe_fd = fds[1];
    mju_user_error = OnProbeMujocoError;
    try {
      const std::unique_ptr<GlContext> gl = MakeGl(backend, width, height);
      mjrContext context;
      mjr_defaultContext(&context);
      mjr_makeContext(m, &context, mjFONTSCALE_100);
      mjr_setBuffer(mjFB_OFFSCREEN, &context);
      if (context.currentBuffer != mjFB_OFFSCREEN) {
        ProbeWrite(std::string(gl->backend()) + ": MuJoCo could not use its offscreen framebuffer");
        std::_Exit(1);
      }
    } catch (const std::exception& e) {
      ProbeWrite(e.what());
      std::_Exit(1);
    }
    std::_Exit(0);
  }
  ::close(fds[1]);
  std::string why;
  char buf[512];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof(buf))) != 0;) {
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    why.append(buf, static_cast<size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  if (WIFSIGNALED(status)) why += (why.empty() ? "" : "; ") + std::string("the probe died of signal ") + std::to_string(WTERMSIG(status));
  return why.empty() ? "failed without a message" : why;
}

/// The offscreen context for rendering `m` at width x height: `backend`, or for kAuto EGL when it
/// works with MuJoCo (a GPU, or Mesa's software renderer), else OSMesa. Sets g_gl_backend and
/// g_gl_tried; throws GlUnavailable naming each backend tried and why it failed.
std::unique_ptr<GlContext> OpenGl(Backend backend, const mjModel* m, int width, int height) {
  g_gl_tried.clear();
  if (backend == Backend::kAuto) {
    const std::string why = ProbeGl(Backend::kEgl, m, width, height);
    if (why.empty()) {
      backend = Backend::kEgl;
    } else {
      g_gl_tried = (why.rfind("EGL", 0) == 0 ? "" : "EGL: ") + why;
      backend = Backend::kOsMesa;
    }
  }
  g_gl_backend = backend == Backend::kEgl ? "EGL" : "OSMesa";
  try {
    return MakeGl(backend, width, height);
  } catch (const GlUnavailable& e) {
    throw GlUnavailable("no offscreen GL: " + std::string(e.what()) + (g_gl_tried.empty() ? "" : "; tried first: " + g_gl_tried));
  }
}

// ---------------------------------------------------------------------------------------------
// the encoder

/// The full path of `program` on PATH, or "".
std::string FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const std::string p = dir + "/" + program;
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  return "";
}

/// Raw frames as GL reads them (BGRA, rows bottom to top) piped to ffmpeg, H.264 in MP4, into a
/// temporary file beside `out` that Finish() renames over it. The frames go to ffmpeg from a
/// thread of their own, so that rendering goes on while ffmpeg takes the last: Acquire() a frame
/// buffer (one of kSlots), fill it, Submit() it. Destroyed unfinished, the writer stops ffmpeg and
/// removes the file.
class VideoWriter {
 public:
  static constexpr int kSlots = 3;
  static constexpr int kBytesPerPixel = 4;

  /// `preset`: x264's speed preset (ultrafast ... veryslow).
  VideoWriter(const std::string& out, int width, int height, double fps, const std::string& preset)
      : out_(out), frame_bytes_(static_cast<size_t>(kBytesPerPixel) * width * height) {
    const std::string ffmpeg = FindOnPath("ffmpeg");
    if (ffmpeg.empty()) {
      throw RenderError("ffmpeg not found on PATH: it encodes the video; install it with apt-get install ffmpeg "
                        "(or tools/mimic setup)");
    }
    const std::filesystem::path p(out);
    const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : ".";
    if (!std::filesystem::is_directory(dir)) throw RenderError(out + ": the directory " + dir.string() + " does not exist");
    partial_ = (dir / ("." + p.filename().string() + ".partial-" + std::to_string(::getpid()))).string();
    log_ = partial_ + ".log";
    g_partial_path = partial_;

    char size[32], rate[32];
    std::snprintf(size, sizeof(size), "%dx%d", width, height);
    std::snprintf(rate, sizeof(rate), "%.6g", fps);
    // vflip: GL's rows run bottom to top (ffmpeg flips by a negative stride, without a copy)
    std::vector<std::string> args = {ffmpeg, "-hide_banner", "-nostdin", "-loglevel", "error", "-y",
                                     "-f", "rawvideo", "-pix_fmt", "bgra", "-s", size, "-r", rate, "-i", "-",
                                     "-vf", "vflip", "-c:v", "libx264", "-preset", preset, "-crf", "20", "-pix_fmt", "yuv420p",
                                     "-movflags", "+faststart", "-f", "mp4", partial_};
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw RenderError("cannot create a pipe to ffmpeg: " + std::string(std::strerror(errno)));
    // room for a whole frame in the pipe, so that a write rarely waits on ffmpeg
    ::fcntl(fds[1], F_SETPIPE_SZ, static_cast<int>(std::min<size_t>(frame_bytes_, 1 << 20)));
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[0], 0);
    posix_spawn_file_actions_addopen(&actions, 1, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int rc = posix_spawn(&pid_, ffmpeg.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[0]);
    if (rc != 0) {
      ::close(fds[1]);
      throw RenderError(ffmpeg + ": cannot start: " + std::strerror(rc));
    }
    g_ffmpeg_pid = pid_;
    fd_ = fds[1];
    for (auto& s : slots_) s.resize(frame_bytes_);
    thread_ = std::thread([this] {
      pthread_setname_np(pthread_self(), "frame-writer");
      WriteFrames();
    });
  }

  ~VideoWriter() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closing_ = true;
    }
    changed_.notify_all();
    if (pid_ > 0) ::kill(pid_, SIGTERM);  // a write blocked on ffmpeg fails
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) ::close(fd_);
    if (pid_ > 0) {
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    if (!finished_) ::unlink(partial_.c_str());
    ::unlink(log_.c_str());
    g_partial_path.clear();
    g_ffmpeg_pid = -1;
  }
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// A buffer for the next frame, frame_bytes() long; waits while every buffer is queued. Throws
  /// RenderError when ffmpeg stopped taking frames.
  unsigned char* Acquire() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return queued_ < kSlots || !error_.empty(); });
    if (!error_.empty()) throw RenderError(error_);
    return slots_[(next_ + queued_) % kSlots].data();
  }
  /// Queues the frame in the buffer of the last Acquire().
  void Submit() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++queued_;
    }
    changed_.notify_all();
    ++frames_;
  }

  /// Ends the stream, waits for ffmpeg and renames the video into place.
  void Finish() {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [&] { return queued_ == 0 || !error_.empty(); });
      closing_ = true;
    }
    changed_.notify_all();
    thread_.join();
    if (!error_.empty()) throw RenderError(error_);
    ::close(fd_);
    fd_ = -1;
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw RenderError("ffmpeg failed: " + LogTail());
    if (std::rename(partial_.c_str(), out_.c_str()) != 0) {
      throw RenderError(out_ + ": cannot rename the finished video into place: " + std::strerror(errno));
    }
    finished_ = true;
  }

  int frames() const { return frames_; }
  size_t frame_bytes() const { return frame_bytes_; }

 private:
  // the writer thread: the queued frames, oldest first, into the pipe
  void WriteFrames() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      changed_.wait(lock, [&] { return queued_ > 0 || closing_; });
      if (queued_ == 0) return;
      const unsigned char* frame = slots_[next_].data();
      lock.unlock();
      size_t done = 0;
      bool ok = true;
      while (done < frame_bytes_) {
        const ssize_t n = ::write(fd_, frame + done, frame_bytes_ - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
          ok = false;
          break;
        }
        done += static_cast<size_t>(n);
      }
      lock.lock();
      if (!ok) {
        if (!closing_) error_ = "ffmpeg stopped reading frames: " + LogTail();
        else error_ = "interrupted";
        changed_.notify_all();
        return;
      }
      next_ = (next_ + 1) % kSlots;
      --queued_;
      changed_.notify_all();
    }
  }

  std::string LogTail() const {
    std::ifstream in(log_);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    if (text.size() > 600) text = "..." + text.substr(text.size() - 600);
    return text.empty() ? "(ffmpeg said nothing)" : text;
  }

  std::string out_, partial_, log_;
  size_t frame_bytes_;
  pid_t pid_ = -1;
  int fd_ = -1;
  int frames_ = 0;
  bool finished_ = false;
  std::vector<unsigned char> slots_[kSlots];
  std::mutex mutex_;
  std::condition_variable changed_;
  int next_ = 0;    // the oldest queued slot
  int queued_ = 0;  // slots queued for the writer
  bool closing_ = false;
  std::string error_;
  std::thread thread_;
};

// ---------------------------------------------------------------------------------------------
// the scene

/// Wall-clock seconds of the steps of a frame, summed over the frames.
struct StepTimes {
  double scene = 0;   // MuJoCo's kinematics and abstract scene, the markers and the text
  double draw = 0;    // mjr_render and the text overlays: GL's commands (with the vertex work)
  double raster = 0;  // glFinish: the rasteriser's threads finishing the frame
  double read = 0;    // glReadPixels
  double wait = 0;    // waiting for a free frame buffer: the encoder is behind
};

/// Seconds since the last Lap() (or the construction).
class Stopwatch {
 public:
  double Lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

/// RGBA of a residual: green at 0, yellow at half the scale, red from the scale on.
void ResidualColour(double residual, double scale, float rgba[4]) {
  const double t = std::clamp(residual / scale, 0.0, 1.0);
  if (t < 0.5) {
    const float u = static_cast<float>(2 * t);
    rgba[0] = 0.15f + 0.85f * u, rgba[1] = 0.8f + 0.1f * u, rgba[2] = 0.2f - 0.1f * u;
  } else {
    const float u = static_cast<float>(2 * t - 1);
    rgba[0] = 1.0f - 0.1f * u, rgba[1] = 0.9f - 0.8f * u, rgba[2] = 0.1f;
  }
  rgba[3] = 1.0f;
}

/// DB's MuJoCo model and data, the abstract scene and the GL context of MuJoCo, and the view.
class DbRenderer {
 public:
  /// `samples`: multisampling (0 none); `shadows`: a shadow pass for the key light; `backend`:
  /// the offscreen GL (OpenGl).
  DbRenderer(const mimic::KinematicModel& db, int width, int height, int samples, bool shadows, Backend backend)
      : model_(mimic::LoadDbMujocoModel()), width_(width), height_(height), shadows_(shadows) {
    mjModel* m = model_.get();
    // the offscreen framebuffer must hold the frame
    m->vis.global.offwidth = width;
    m->vis.global.offheight = height;
    m->vis.quality.offsamples = samples;
    m->vis.quality.shadowsize = 1024;
    // 16 slices and 8 stacks per sphere and capsule (MuJoCo's defaults, 28 and 16, cost twice the
    // time in software GL for no visible gain at this size)
    m->vis.quality.numslices = 16;
    m->vis.quality.numstacks = 8;
    m->vis.map.znear = 0.01;
    // a light metal robot, darker links for the lower body
    for (int g = 0; g < m->ngeom; ++g) {
      const float rgba[4] = {0.72f, 0.75f, 0.80f, 1.0f};
      std::copy(rgba, rgba + 4, m->geom_rgba + 4 * g);
    }
    // a soft headlight; the key light is added per frame (it casts the shadows)
    m->vis.headlight.ambient[0] = m->vis.headlight.ambient[1] = m->vis.headlight.ambient[2] = 0.25f;
    m->vis.headlight.diffuse[0] = m->vis.headlight.diffuse[1] = m->vis.headlight.diffuse[2] = 0.35f;
    m->vis.headlight.specular[0] = m->vis.headlight.specular[1] = m->vis.headlight.specular[2] = 0.1f;

    data_.reset(mj_makeData(m));
    second_.reset(mj_makeData(m));
    for (const mimic::Joint& j : db.joints()) {
      const int id = mj_name2id(m, mjOBJ_JOINT, j.name.c_str());
      if (id < 0) throw RenderError(mimic::DbUrdfPath() + ": MuJoCo's model lacks DB's joint " + j.name);
      qpos_address_.push_back(m->jnt_qposadr[id]);
    }
    pelvis_body_ = mj_name2id(m, mjOBJ_BODY, "pelvis");
    if (pelvis_body_ < 0) throw RenderError(mimic::DbUrdfPath() + ": MuJoCo's model has no body 'pelvis'");

    mjv_defaultOption(&option_);
    mjv_defaultScene(&scene_);
    mjv_makeScene(m, &scene_, 4000);
    mjv_defaultCamera(&camera_);
    camera_.type = mjCAMERA_FREE;
    gl_ = OpenGl(backend, m, width, height);
    mjr_defaultContext(&context_);
    mjr_makeContext(m, &context_, mjFONTSCALE_100);
    mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    if (context_.currentBuffer != mjFB_OFFSCREEN) {
      throw RenderError("no offscreen GL: MuJoCo could not use its offscreen framebuffer under " + g_gl_backend);
    }
    gl_finish_ = reinterpret_cast<void (*)()>(gl_->Proc("glFinish"));
    gl_read_pixels_ = reinterpret_cast<void (*)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*)>(gl_->Proc("glReadPixels"));
    gl_pixel_store_ = reinterpret_cast<void (*)(GLenum, GLint)>(gl_->Proc("glPixelStorei"));
    gl_bind_framebuffer_ = reinterpret_cast<void (*)(GLenum, GLuint)>(gl_->Proc("glBindFramebuffer"));
    gl_blit_framebuffer_ =
        reinterpret_cast<void (*)(GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLbitfield, GLenum)>(gl_->Proc("glBlitFramebuffer"));
    auto get_string = reinterpret_cast<const GLubyte* (*)(GLenum)>(gl_->Proc("glGetString"));
    if (!gl_finish_ || !gl_read_pixels_ || !gl_pixel_store_ || !gl_bind_framebuffer_ || !gl_blit_framebuffer_ || !get_string) {
      throw RenderError("no offscreen GL: " + g_gl_backend + " lacks glFinish, glReadPixels, glPixelStorei or glBlitFramebuffer");
    }
    const GLubyte* renderer = get_string(GL_RENDERER);
    const GLubyte* version = get_string(GL_VERSION);
    gl_name_ = g_gl_backend + (gl_->where().empty() ? "" : " (" + gl_->where() + ")") + ", " + (renderer ? reinterpret_cast<const char*>(renderer) : "?") + ", OpenGL " +
               (version ? reinterpret_cast<const char*>(version) : "?");
    if (renderer && std::strstr(reinterpret_cast<const char*>(renderer), "llvmpipe")) {
      const char* threads = std::getenv("LP_NUM_THREADS");
      gl_name_ += std::string(", LP_NUM_THREADS ") + (threads ? threads : "unset");
    }
    std::fprintf(stderr, "GL: %s%s\n", gl_name_.c_str(), g_gl_tried.empty() ? "" : (" (" + g_gl_tried + ")").c_str());
    gl_pixel_store_(GL_PACK_ALIGNMENT, 1);
    viewport_ = {0, 0, width, height};
    CaptureGlyphs();

    // the floor: a checkerboard under DB's feet at zero configuration
    SetJointAngles(data_.get(), Eigen::VectorXd::Zero(db.num_joints()));
    double lowest = 0.0;
    for (int g = 0; g < m->ngeom; ++g) lowest = std::min(lowest, data_->geom_xpos[3 * g + 2] - m->geom_rbound[g]);
    floor_z_ = lowest;
  }
  ~DbRenderer() {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
  }

  const mjModel* model() const { return model_.get(); }
  mjData* data() { return data_.get(); }
  mjData* second() { return second_.get(); }
  double floor_z() const { return floor_z_; }

  /// Sets DB's joints (KinematicModel order, rad) in `d` and computes its kinematics.
  void SetJointAngles(mjData* d, const Eigen::Ref<const Eigen::VectorXd>& theta) {
    for (size_t j = 0; j < qpos_address_.size(); ++j) d->qpos[qpos_address_[j]] = theta[static_cast<Eigen::Index>(j)];
    mj_kinematics(model_.get(), d);
  }

  /// DB's pelvis in MuJoCo's world (after SetJointAngles; fixed: DB is mounted there).
  Eigen::Isometry3d X_mj_pelvis(const mjData* d) const {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r) {
      X.translation()[r] = d->xpos[3 * pelvis_body_ + r];
      for (int c = 0; c < 3; ++c) X.linear()(r, c) = d->xmat[9 * pelvis_body_ + 3 * r + c];
    }
    return X;
  }

  /// Grows `lo`/`hi` by the bounding spheres of DB's geoms in `d`, shifted by `offset`.
  void Extend(const mjData* d, const Eigen::Vector3d& offset, Eigen::Vector3d& lo, Eigen::Vector3d& hi) const {
    for (int g = 0; g < model_->ngeom; ++g) {
      const Eigen::Vector3d c = Eigen::Vector3d(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]) + offset;
      lo = lo.cwiseMin(c - Eigen::Vector3d::Constant(model_->geom_rbound[g]));
      hi = hi.cwiseMax(c + Eigen::Vector3d::Constant(model_->geom_rbound[g]));
    }
  }

  /// Points the camera at the box lo-hi from `azimuth` and `elevation` (deg), at the distance
  /// where the box fills the frame with a margin.
  void Frame(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double azimuth, double elevation) {
    const Eigen::Vector3d centre = 0.5 * (lo + hi);
    for (int a = 0; a < 3; ++a) camera_.lookat[a] = centre[a];
    camera_.azimuth = azimuth;
    camera_.elevation = elevation;
    const double fovy = model_->vis.global.fovy * M_PI / 180.0;
    const double aspect = static_cast<double>(width_) / height_;
    const double tan_y = std::tan(fovy / 2), tan_x = tan_y * aspect;
    // the box's extent across and up the view, from its 8 corners
    const double az = azimuth * M_PI / 180.0, el = elevation * M_PI / 180.0;
    const Eigen::Vector3d forward(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d up = right.cross(forward);
    // margins: 8 % at the sides, 25 % at the top and bottom, where the text lines are
    double distance = 0.0;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
      const Eigen::Vector3d v = corner - centre;
      const double depth = v.dot(forward);  // towards the far side: nearer corners need more room
      distance = std::max({distance, 1.08 * std::abs(v.dot(right)) / tan_x - depth, 1.25 * std::abs(v.dot(up)) / tan_y - depth});
    }
    camera_.distance = distance;
    std::fprintf(stderr, "camera: azimuth %.0f deg, elevation %.0f deg, %.2f m from (%.2f, %.2f, %.2f) m; the box %.2f x %.2f x %.2f m\n",
                 azimuth, elevation, camera_.distance, centre.x(), centre.y(), centre.z(), hi.x() - lo.x(), hi.y() - lo.y(),
                 hi.z() - lo.z());
  }

  /// Starts a frame: DB's geoms from `d`, the floor, the key light.
  void BeginScene(mjData* d) {
    mjv_updateScene(model_.get(), d, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
    scene_.flags[mjRND_SHADOW] = shadows_;
    scene_.flags[mjRND_REFLECTION] = 0;
    scene_.flags[mjRND_SKYBOX] = 0;
    scene_.flags[mjRND_HAZE] = 0;
    scene_.flags[mjRND_FOG] = 0;
    // the floor: an 8 m square with a 0.5 m grid, centred under the view; a backdrop behind it
    const double half = 3.0, step = 0.5;
    const double cx = std::round(camera_.lookat[0] / step) * step, cy = std::round(camera_.lookat[1] / step) * step;
    const float floor_rgba[4] = {0.58f, 0.60f, 0.64f, 1.0f}, grid_rgba[4] = {0.40f, 0.42f, 0.46f, 1.0f};
    const mjtNum floor_size[3] = {half, half, 0.01}, floor_pos[3] = {cx, cy, floor_z_ - 0.01};
    AddGeom(mjGEOM_BOX, floor_size, floor_pos, nullptr, floor_rgba);
    for (int i = 0; i <= static_cast<int>(2 * half / step); ++i) {
      const double u = -half + i * step;
      AddConnector(mjGEOM_LINE, 1.5, {cx + u, cy - half, floor_z_ + 0.001}, {cx + u, cy + half, floor_z_ + 0.001}, grid_rgba);
      AddConnector(mjGEOM_LINE, 1.5, {cx - half, cy + u, floor_z_ + 0.001}, {cx + half, cy + u, floor_z_ + 0.001}, grid_rgba);
    }
    {
      // a vertical wall across the view, beyond the floor's far edge
      const double az = camera_.azimuth * M_PI / 180.0;
      const Eigen::Vector2d forward(std::cos(az), std::sin(az));
      const Eigen::Vector2d at = Eigen::Vector2d(camera_.lookat[0], camera_.lookat[1]) + (half + 1.0) * forward;
      const mjtNum size[3] = {0.01, 30.0, 15.0}, pos[3] = {at.x(), at.y(), floor_z_};
      const mjtNum c = std::cos(az), s = std::sin(az);
      const mjtNum mat[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
      const float rgba[4] = {0.22f, 0.25f, 0.30f, 1.0f};
      AddGeom(mjGEOM_BOX, size, pos, mat, rgba);
    }
    // a key light from above, in front and to DB's right, casting shadows
    if (scene_.nlight < mjMAXLIGHT) {
      mjvLight& l = scene_.lights[scene_.nlight++];
      std::memset(&l, 0, sizeof(l));
      const float pos[3] = {static_cast<float>(camera_.lookat[0] + 2.5), static_cast<float>(camera_.lookat[1] - 1.5),
                            static_cast<float>(floor_z_ + 4.0)};
      const Eigen::Vector3f dir = (Eigen::Vector3f(static_cast<float>(camera_.lookat[0]), static_cast<float>(camera_.lookat[1]),
                                                   static_cast<float>(floor_z_)) - Eigen::Vector3f(pos[0], pos[1], pos[2]))
                                      .normalized();
      for (int a = 0; a < 3; ++a) {
        l.pos[a] = pos[a];
        l.dir[a] = dir[a];
        l.ambient[a] = 0.15f;
        l.diffuse[a] = 0.65f;
        l.specular[a] = 0.3f;
      }
      l.attenuation[0] = 1.0f;
      l.cutoff = 60.0f;
      l.exponent = 2.0f;
      l.directional = 1;
      l.castshadow = shadows_;
    }
  }

  /// Adds the geoms of `d` (DB in another posture) shifted by `offset` and tinted `rgba`.
  void AddRobot(mjData* d, const Eigen::Vector3d& offset, const float rgba[4]) {
    const int first = scene_.ngeom;
    mjv_addGeoms(model_.get(), d, &option_, nullptr, mjCAT_DYNAMIC, &scene_);
    for (int g = first; g < scene_.ngeom; ++g) {
      for (int a = 0; a < 3; ++a) scene_.geoms[g].pos[a] += static_cast<float>(offset[a]);
      std::copy(rgba, rgba + 4, scene_.geoms[g].rgba);
    }
  }

  /// A decoration geom (mjv_initGeom's arguments); false when the scene is full.
  bool AddGeom(int type, const mjtNum size[3], const mjtNum pos[3], const mjtNum mat[9], const float rgba[4]) {
    if (scene_.ngeom >= scene_.maxgeom) return false;
    mjvGeom* g = scene_.geoms + scene_.ngeom++;
    mjv_initGeom(g, type, size, pos, mat, rgba);
    g->category = mjCAT_DECOR;
    return true;
  }
  void AddSphere(const Eigen::Vector3d& p, double radius, const float rgba[4]) {
    const mjtNum size[3] = {radius, radius, radius};
    const mjtNum pos[3] = {p.x(), p.y(), p.z()};
    AddGeom(mjGEOM_SPHERE, size, pos, nullptr, rgba);
  }
  void AddCapsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, const float rgba[4]) {
    AddConnector(mjGEOM_CAPSULE, radius, a, b, rgba);
  }
  /// A connector geom from a to b (mjv_makeConnector: width in m, for a line in pixels).
  void AddConnector(int type, double width, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const float rgba[4]) {
    if ((a - b).norm() < 1e-6 || scene_.ngeom >= scene_.maxgeom) return;
    mjvGeom* g = scene_.geoms + scene_.ngeom++;
    mjv_initGeom(g, type, nullptr, nullptr, nullptr, rgba);
    mjv_makeConnector(g, type, width, a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
    g->category = mjCAT_DECOR;
  }

  /// Renders the scene with `top_left` and `bottom_left` text into `bgra` (width x height x 4
  /// bytes, BGRA, the bottom row first, as GL reads it); adds the time of each step to `t`.
  void Render(const char* top_left, const char* bottom_left, unsigned char* bgra, StepTimes& t) {
    Stopwatch w;
    mjr_render(viewport_, &scene_, &context_);
    t.draw += w.Lap();
    // the rasteriser's threads finish the frame
    gl_finish_();
    t.raster += w.Lap();
    // multisampled: resolved into the second framebuffer first (as mjr_readPixels does)
    if (context_.offSamples) {
      gl_bind_framebuffer_(GL_READ_FRAMEBUFFER, context_.offFBO);
      gl_bind_framebuffer_(GL_DRAW_FRAMEBUFFER, context_.offFBO_r);
      gl_blit_framebuffer_(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
      gl_bind_framebuffer_(GL_READ_FRAMEBUFFER, context_.offFBO_r);
    }
    // BGRA: the layout of the software renderer's colour buffer, read without a conversion
    gl_read_pixels_(0, 0, width_, height_, GL_BGRA, GL_UNSIGNED_BYTE, bgra);
    if (context_.offSamples) mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    t.read += w.Lap();
    // the text, as mjr_overlay draws it, into the frame in memory: through GL, Mesa's glBitmap path
    // made the draw calls wait for the rasteriser and a second rasterisation pass (1.5 ms per frame)
    if (*top_left) Overlay(mjGRID_TOPLEFT, top_left, bgra);
    if (*bottom_left) Overlay(mjGRID_BOTTOMLEFT, bottom_left, bgra);
    t.scene += w.Lap();
  }

  /// The backend, GL_RENDERER and GL_VERSION.
  const std::string& gl_name() const { return gl_name_; }

 private:
  static constexpr int kFirstGlyph = 32, kLastGlyph = 126;  // MuJoCo's printable characters

  /// MuJoCo's normal font as pixel masks: each character drawn once by mjr_text, white on black,
  /// in a grid in the offscreen buffer, and read back (glyphs_[c]: charHeight rows from the bottom,
  /// charWidth[c] columns).
  void CaptureGlyphs() {
    const int cell_w = 2 + *std::max_element(context_.charWidth + kFirstGlyph, context_.charWidth + kLastGlyph + 1);
    const int cell_h = 2 + context_.charHeight;
    const int per_row = std::max(1, width_ / cell_w);
    if (cell_h * ((kLastGlyph - kFirstGlyph) / per_row + 1) > height_) {
      throw RenderError("MuJoCo's font does not fit the frame to capture its glyphs");
    }
    auto viewport = reinterpret_cast<void (*)(GLint, GLint, GLsizei, GLsizei)>(gl_->Proc("glViewport"));
    auto clear_color = reinterpret_cast<void (*)(GLfloat, GLfloat, GLfloat, GLfloat)>(gl_->Proc("glClearColor"));
    auto clear = reinterpret_cast<void (*)(GLbitfield)>(gl_->Proc("glClear"));
    if (!viewport || !clear_color || !clear) throw RenderError("no offscreen GL: " + g_gl_backend + " lacks glViewport or glClear");
    viewport(0, 0, width_, height_);
    clear_color(0, 0, 0, 1);
    clear(GL_COLOR_BUFFER_BIT);
    auto cell = [&](int c) { return std::pair<int, int>{((c - kFirstGlyph) % per_row) * cell_w + 1, ((c - kFirstGlyph) / per_row) * cell_h + 1}; };
    for (int c = kFirstGlyph; c <= kLastGlyph; ++c) {
      const char text[2] = {static_cast<char>(c), 0};
      const auto [x, y] = cell(c);
      // at the pixel's centre: glBitmap draws from the raster position rounded down
      mjr_text(mjFONT_NORMAL, text, &context_, (x + 0.5f) / width_, (y + 0.5f) / height_, 1, 1, 1);
    }
    std::vector<unsigned char> bgra(static_cast<size_t>(4) * width_ * height_);
    gl_read_pixels_(0, 0, width_, height_, GL_BGRA, GL_UNSIGNED_BYTE, bgra.data());
    for (int c = kFirstGlyph; c <= kLastGlyph; ++c) {
      const auto [x, y] = cell(c);
      std::vector<bool>& mask = glyphs_[c];
      mask.assign(static_cast<size_t>(context_.charWidth[c]) * context_.charHeight, false);
      for (int r = 0; r < context_.charHeight; ++r) {
        for (int k = 0; k < context_.charWidth[c]; ++k) {
          mask[static_cast<size_t>(r) * context_.charWidth[c] + k] = bgra[4 * (static_cast<size_t>(y + r) * width_ + x + k) + 1] > 127;
        }
      }
    }
  }

  /// mjr_overlay's one-column text box (MuJoCo 2.2's layout: 5-pixel padding, the box black at
  /// half opacity, white text) into `bgra` (the frame, the bottom row first): top left or bottom
  /// left.
  void Overlay(int gridpos, const char* text, unsigned char* bgra) const {
    constexpr int kPad = 5;
    const int line_h = context_.charHeight;
    std::vector<std::string> lines(1);
    for (const char* p = text; *p && p - text < mjMAXOVERLAY; ++p) {
      if (*p == '\n') lines.emplace_back();
      else lines.back() += *p;
    }
    if (lines.size() > 1 && lines.back().empty()) lines.pop_back();
    int nc = 0;
    for (const std::string& l : lines) {
      int w = 0;
      for (unsigned char c : l) w += c < 127 ? context_.charWidth[c] : 0;
      nc = std::max(nc, w);
    }
    const int nr = line_h + static_cast<int>(lines.size() - 1) * (kPad + line_h);
    const int box_w = kPad + nc + 8, box_h = kPad + nr;
    const int x0 = viewport_.left + kPad;
    const int y0 = gridpos == mjGRID_TOPLEFT ? viewport_.bottom + viewport_.height - 1 - kPad - box_h : viewport_.bottom + kPad;
    // the box: black blended at alpha 0.5 (an 8-bit alpha of 128: the frame times 127/255)
    for (int y = std::max(0, y0); y < std::min(height_, y0 + box_h); ++y) {
      unsigned char* row = bgra + 4 * static_cast<size_t>(y) * width_;
      for (int x = std::max(0, x0); x < std::min(width_, x0 + box_w); ++x) {
        for (int a = 0; a < 3; ++a) row[4 * x + a] = static_cast<unsigned char>((row[4 * x + a] * 127 + 127) / 255);
      }
    }
    // the lines: from the raster position (3, H - nr) of the box's projection glOrtho(0, W-1, 0, H-1)
    for (size_t i = 0; i < lines.size(); ++i) {
      const int line_nr = line_h + static_cast<int>(i) * (kPad + line_h);
      int gx = x0 + static_cast<int>(std::floor(3.0 * box_w / (box_w - 1)));
      const int gy = y0 + static_cast<int>(std::floor(static_cast<double>(box_h - line_nr) * box_h / (box_h - 1)));
      for (unsigned char c : lines[i]) {
        if (c < kFirstGlyph || c > kLastGlyph) continue;
        const std::vector<bool>& mask = glyphs_[c];
        const int cw = context_.charWidth[c];
        for (int r = 0; r < line_h; ++r) {
          const int y = gy + r;
          if (y < 0 || y >= height_) continue;
          for (int k = 0; k < cw; ++k) {
            const int x = gx + k;
            if (x < 0 || x >= width_ || !mask[static_cast<size_t>(r) * cw + k]) continue;
            std::fill(bgra + 4 * (static_cast<size_t>(y) * width_ + x), bgra + 4 * (static_cast<size_t>(y) * width_ + x) + 3, 255);
          }
        }
        gx += cw;
      }
    }
  }

  std::vector<bool> glyphs_[kLastGlyph + 1];
  mimic::MjModelPtr model_;
  mimic::MjDataPtr data_, second_;
  std::vector<int> qpos_address_;
  int pelvis_body_ = -1;
  int width_, height_;
  bool shadows_;
  double floor_z_ = 0.0;
  mjvOption option_;
  mjvScene scene_;
  mjvCamera camera_;
  mjrContext context_;
  mjrRect viewport_{};
  std::unique_ptr<GlContext> gl_;
  std::string gl_name_;
  void (*gl_finish_)() = nullptr;
  void (*gl_read_pixels_)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*) = nullptr;
  void (*gl_pixel_store_)(GLenum, GLint) = nullptr;
  void (*gl_bind_framebuffer_)(GLenum, GLuint) = nullptr;
  void (*gl_blit_framebuffer_)(GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLint, GLbitfield, GLenum) = nullptr;
};

// ---------------------------------------------------------------------------------------------
// options

struct Options {
  std::string model, trial, joints, recording, out, camera = "front", layout = "overlay", up = "auto";
  int first = -1, last = -1;  // trial frames, file numbering; -1: not given
  int width = 640, height = 480;
  int samples = 0;  // multisampling
  int raster_threads = -1;  // llvmpipe's LP_NUM_THREADS; -1: the environment's, else 0
  double fps = 0.0;  // 0: the default
  double duration = 0.0;  // s of a recording; 0: all
  double residual_scale = 0.030;
  bool shadows = false;
  Backend backend = Backend::kAuto;
  std::string preset = "ultrafast";  // x264's
};

/// Azimuth and elevation (deg) of a --camera value.
std::pair<double, double> CameraAngles(const std::string& view) {
  if (view == "front") return {180.0, -12.0};
  if (view == "back") return {0.0, -12.0};
  if (view == "left") return {-90.0, -12.0};   // DB's left side (+y) faces the camera
  if (view == "right") return {90.0, -12.0};
  if (view == "iso") return {145.0, -20.0};
  double az = 0, el = 0;
  char tail = 0;
  if (std::sscanf(view.c_str(), "%lf,%lf%c", &az, &el, &tail) == 2 && std::isfinite(az) && el > -90 && el < 90) {
    return {az, el};
  }
  throw std::invalid_argument("--camera: expected front, back, left, right, iso or AZIMUTH,ELEVATION (deg), got '" +
                              view + "'");
}

/// The frame rate of the video: --fps, else the clip's rate when at most 60 Hz, else 30.
double VideoRate(const Options& o, double clip_rate) {
  if (o.fps > 0) return o.fps;
  return clip_rate > 0 && clip_rate <= 60.0 ? clip_rate : 30.0;
}

/// The instants (s, from the first) at which video frames fall in a clip of `duration` s.
int VideoFrames(double duration, double fps) { return static_cast<int>(std::floor(duration * fps + 1e-9)) + 1; }

double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/// ffmpeg's CPU time: its user and system time once it has been waited for (getrusage of the
/// children).
double ChildrenCpuSeconds() {
  rusage u{};
  ::getrusage(RUSAGE_CHILDREN, &u);
  return u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec + 1e-6 * u.ru_stime.tv_usec;
}

/// CPU seconds of this process's live threads by name (/proc/self/task: the main thread
/// "mimic-render", the rasteriser's "llvmpipe-N", the "frame-writer").
std::map<std::string, double> ThreadCpuSeconds() {
  std::map<std::string, double> cpu;
  const double tick = static_cast<double>(::sysconf(_SC_CLK_TCK));
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    std::ifstream comm_file(task.path() / "comm"), stat_file(task.path() / "stat");
    std::string comm, stat;
    std::getline(comm_file, comm);
    std::getline(stat_file, stat);
    // after the ")" closing the name: state, then fields 4..; utime and stime are fields 14 and 15
    const size_t close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream fields(stat.substr(close + 2));
    std::string field;
    double utime = 0, stime = 0;
    for (int k = 3; k <= 15 && fields >> field; ++k) {
      if (k == 14) utime = std::atof(field.c_str());
      if (k == 15) stime = std::atof(field.c_str());
    }
    const std::string group = comm.rfind("llvmpipe", 0) == 0 ? "llvmpipe" : comm;
    cpu[group] += (utime + stime) / tick;
  }
  return cpu;
}

/// The times of a render: its steps, the CPU time of the process, of its threads and of ffmpeg, from the
/// first frame (the setup, with the GL context and its shaders, left out).
struct Timing {
  StepTimes steps;
  double cpu_start = CpuSeconds();
  double children_cpu_start = ChildrenCpuSeconds();
  std::map<std::string, double> threads_start = ThreadCpuSeconds();
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
};

void PrintSummary(const std::string& out, int frames, int width, int height, double fps, const std::string& gl,
                  const std::string& preset, const Timing& t) {
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t.start).count();
  const double cpu = CpuSeconds() - t.cpu_start, encoder_cpu = ChildrenCpuSeconds() - t.children_cpu_start;
  const StepTimes& s = t.steps;
  const double render = s.scene + s.draw + s.raster + s.read;
  const double ms = frames ? 1e3 / frames : 0.0;
  std::printf("wrote %s: %d frames, %dx%d, %.6g fps\n", out.c_str(), frames, width, height, fps);
  std::printf("  render: %.1f frames/s (%.2f ms per frame: scene %.2f, GL draw %.2f, raster %.2f, read-back %.2f); overall "
              "with encoding: %.1f frames/s\n",
              render > 0 ? frames / render : 0.0, ms * render, ms * s.scene, ms * s.draw, ms * s.raster, ms * s.read,
              total > 0 ? frames / total : 0.0);
  std::string threads;
  for (const auto& [name, total_seconds] : ThreadCpuSeconds()) {
    const auto before = t.threads_start.find(name);
    const double seconds = total_seconds - (before == t.threads_start.end() ? 0.0 : before->second);
    if (ms * seconds < 0.005) continue;  // idle helpers (Mesa's disk cache)
    char part[96];
    std::snprintf(part, sizeof(part), "%s%s %.2f", threads.empty() ? "" : ", ", name.c_str(), ms * seconds);
    threads += part;
  }
  std::printf("  CPU per frame: %.2f ms rendering (by thread: %s), %.2f ms encoding (ffmpeg, x264 %s); "
              "%.2f ms per frame waiting for the encoder; GL: %s\n",
              ms * cpu, threads.c_str(), ms * encoder_cpu, preset.c_str(), ms * s.wait, gl.c_str());
}

// ---------------------------------------------------------------------------------------------
// a trial with its joint trajectory

constexpr double kMeasuredRadius = 0.016, kPredictedRadius = 0.009;  // m, the marker spheres

int RenderTrial(const Options& o) {
  const mimic::PerformerModel model = mimic::LoadPerformerModel(o.model);
  const mimic::KinematicModel& kin = model.kinematics;
  const mimic::JointClip clip = mimic::ReadJointClipCsv(o.joints, kin);
  mimic::MarkerTrial trial = mimic::ReadCaptureFile(o.trial);
  for (const std::string& w : trial.warnings) std::cerr << "warning: " << w << "\n";
  const std::vector<int> columns = mimic::ModelColumns(model, trial);
  {
    // the trial in mimic's z-up world, as mimic-convert put it
    std::vector<int> upper, lower;
    for (size_t i = 0; i < columns.size(); ++i) {
      const mimic::BodyPart p = model.markers[i].part;
      if (columns[i] < 0) continue;
      if (p == mimic::BodyPart::kHead || p == mimic::BodyPart::kTorso) upper.push_back(columns[i]);
      if (p == mimic::BodyPart::kLeftFoot || p == mimic::BodyPart::kRightFoot) lower.push_back(columns[i]);
    }
    std::cerr << mimic::OrientTrial(trial, o.up, upper, lower) << "\n";
  }

  // the CSV rows to render: those of the trial's frames in FIRST-LAST
  const int trial_last = trial.first_frame + trial.num_frames() - 1;
  const int first = o.first >= 0 ? o.first : trial.first_frame, last = o.last >= 0 ? o.last : trial_last;
  if (o.first >= 0 && (first < trial.first_frame || last > trial_last)) {
    throw RenderError(o.trial + ": frames " + std::to_string(first) + "-" + std::to_string(last) + " are outside the trial (frames " +
                      std::to_string(trial.first_frame) + "-" + std::to_string(trial_last) + ")");
  }
  std::vector<int> rows;
  for (int k = 0; k < clip.num_frames(); ++k) {
    const std::int64_t f = clip.frame[k];
    if (f < first || f > last) continue;
    if (f < trial.first_frame || f > trial_last) {
      throw RenderError(o.joints + ": frame " + std::to_string(f) + " is not a frame of " + o.trial + " (frames " +
                        std::to_string(trial.first_frame) + "-" + std::to_string(trial_last) +
                        "): was the CSV converted from this trial?");
    }
    rows.push_back(k);
  }
  if (rows.empty()) {
    throw RenderError(o.joints + ": no row for the trial's frames " + std::to_string(first) + "-" + std::to_string(last));
  }
  const double clip_rate = trial.rate_hz;
  const double fps = VideoRate(o, clip_rate);
  const double t0 = clip.time[rows.front()], duration = clip.time[rows.back()] - t0;
  const int frames = VideoFrames(duration, fps);
  // the row nearest each video frame's instant
  std::vector<int> row_of(frames);
  for (int v = 0, k = 0; v < frames; ++v) {
    const double t = t0 + v / fps;
    while (k + 1 < static_cast<int>(rows.size()) && std::abs(clip.time[rows[k + 1]] - t) <= std::abs(clip.time[rows[k]] - t)) ++k;
    row_of[v] = rows[k];
  }

  DbRenderer r(kin, o.width, o.height, o.samples, o.shadows, o.backend);
  mimic::KinematicsWorkspace ws(kin);
  const std::vector<mimic::BodyPoint> points = model.BodyPoints();
  const int pelvis_link = kin.root_link();
  const Eigen::Isometry3d X_mj_pelvis = [&] {
    r.SetJointAngles(r.data(), clip.theta[rows.front()]);
    return r.X_mj_pelvis(r.data());
  }();

  // side layout: the capture volume turned so that the performer faces the camera at the first
  // frame, its pelvis 1.4 m to DB's right at DB's pelvis height
  const bool side = o.layout == "side";
  Eigen::Isometry3d X_view_world = Eigen::Isometry3d::Identity();
  if (side) {
    mimic::UpdateKinematics(kin, clip.r[rows.front()], clip.d[rows.front()], clip.theta[rows.front()], ws);
    const Eigen::Isometry3d X_world_pelvis = mimic::LinkPose(kin, ws, pelvis_link);
    const Eigen::Vector3d x = ws.X_world_B.linear().col(0);
    const double heading = std::atan2(x.y(), x.x());
    X_view_world.linear() = Eigen::AngleAxisd(-heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d target = X_mj_pelvis.translation() + Eigen::Vector3d(0, -1.4, 0);
    X_view_world.translation() = target - X_view_world.linear() * X_world_pelvis.translation();
  }
  // where the performer is drawn at frame `row`: X_view_world (side) or the pelvis on DB's
  auto PerformerToView = [&](int row) -> Eigen::Isometry3d {
    mimic::UpdateKinematics(kin, clip.r[row], clip.d[row], clip.theta[row], ws);
    if (side) return X_view_world;
    return X_mj_pelvis * mimic::LinkPose(kin, ws, pelvis_link).inverse();
  };

  // the camera: the box of DB (and, side by side, the performer's markers) over the clip
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (int v = 0; v < frames; v += std::max(1, frames / 50)) {
    const int row = row_of[v];
    r.SetJointAngles(r.data(), clip.theta[row]);
    r.Extend(r.data(), Eigen::Vector3d::Zero(), lo, hi);
    const Eigen::Isometry3d X = PerformerToView(row);
    for (const mimic::BodyPoint& p : points) {
      const Eigen::Vector3d q = X * mimic::PointInWorld(ws, p);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  lo.z() = std::min(lo.z(), r.floor_z());
  const auto [azimuth, elevation] = CameraAngles(o.camera);
  r.Frame(lo, hi, azimuth, elevation);

  VideoWriter video(o.out, o.width, o.height, fps, o.preset);
  Timing timing;
  const float predicted_rgba[4] = {0.15f, 0.35f, 0.95f, 1.0f}, unseen_rgba[4] = {0.5f, 0.5f, 0.5f, 1.0f};
  const float bone_rgba[4] = {0.85f, 0.55f, 0.25f, 1.0f};
  std::vector<Eigen::Vector3d> link_view(kin.num_links());
  char top[256], bottom[256];
  for (int v = 0; v < frames; ++v) {
    if (g_stop) throw RenderError("interrupted; no video written");
    const int row = row_of[v];
    const int f = static_cast<int>(clip.frame[row]) - trial.first_frame;
    Stopwatch w;
    r.SetJointAngles(r.data(), clip.theta[row]);
    r.BeginScene(r.data());
    const Eigen::Isometry3d X = PerformerToView(row);
    // markers: measured coloured by residual, predicted small and blue (Eq. 3 at the CSV's pose)
    double sum2 = 0.0;
    int seen = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3d h = mimic::PointInWorld(ws, points[i]);
      const int c = columns[i];
      const bool visible = c >= 0 && trial.visible(f, c);
      if (!visible) {
        r.AddSphere(X * h, kPredictedRadius, unseen_rgba);
        continue;
      }
      const Eigen::Vector3d y = trial.frames[f].col(c);
      const double e = (h - y).norm();
      float rgba[4];
      ResidualColour(e, o.residual_scale, rgba);
      r.AddSphere(X * y, kMeasuredRadius, rgba);
      // the prediction, unless it lies hidden inside the measured marker's sphere
      if (e + kPredictedRadius > kMeasuredRadius) r.AddSphere(X * h, kPredictedRadius, predicted_rgba);
      sum2 += e * e;
      ++seen;
    }
    // side by side: the performer's skeleton, its links' origins joined
    if (side) {
      for (int l = 0; l < kin.num_links(); ++l) link_view[l] = X * mimic::LinkPose(kin, ws, l).translation();
      for (int l = 0; l < kin.num_links(); ++l) {
        const int p = kin.link(l).parent;
        if (p >= 0) r.AddCapsule(link_view[p], link_view[l], 0.018, bone_rgba);
      }
    }
    std::snprintf(top, sizeof(top), "frame %lld  t %.2f s\nmarker RMS %.1f mm (%d seen)", static_cast<long long>(clip.frame[row]),
                  clip.time[row] - t0, seen ? 1e3 * std::sqrt(sum2 / seen) : 0.0, seen);
    std::snprintf(bottom, sizeof(bottom), "%s", side ? "performer (left), DB (right)" : "DB, markers: measured (by residual), predicted (blue)");
    timing.steps.scene += w.Lap();
    unsigned char* frame = video.Acquire();
    timing.steps.wait += w.Lap();
    r.Render(top, bottom, frame, timing.steps);
    video.Submit();
  }
  video.Finish();
  PrintSummary(o.out, video.frames(), o.width, o.height, fps, r.gl_name(), o.preset, timing);
  return 0;
}

// ---------------------------------------------------------------------------------------------
// a recording: the plant beside the performer

int RenderRecording(const Options& o) {
  const mimic::KinematicModel db = mimic::KinematicModel::Db();
  const mimic::tools::RecordedFidelityInput in = mimic::tools::ReadFidelityInput(o.recording, db.num_joints());
  if (in.ignored_bytes) std::cerr << "warning: " << o.recording << ": " << in.ignored_bytes << " bytes at the end are not whole records\n";
  const int64_t t0 = std::max(in.performer.t_ns.front(), in.robot.t_ns.front());
  int64_t t1 = std::min(in.performer.t_ns.back(), in.robot.t_ns.back());
  if (o.duration > 0) t1 = std::min(t1, t0 + static_cast<int64_t>(std::llround(o.duration * 1e9)));
  if (t1 <= t0) {
    throw RenderError(o.recording + ": the body poses (mimic/body_pose) and the plant states (mimic/plant_state) do not "
                      "overlap in time");
  }
  const double fps = o.fps > 0 ? o.fps : 30.0;
  const int frames = VideoFrames(1e-9 * static_cast<double>(t1 - t0), fps);

  DbRenderer r(db, o.width, o.height, o.samples, o.shadows, o.backend);
  const Eigen::Vector3d offset(0, -1.2, 0);  // the performer's DB, to the viewer's left
  // the camera: both robots over the take
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  {
    mimic::SeriesCursor perf(in.performer), robot(in.robot);
    Eigen::VectorXd q(db.num_joints());
    for (int v = 0; v < frames; v += std::max(1, frames / 50)) {
      const int64_t t = t0 + static_cast<int64_t>(std::llround(v * 1e9 / fps));
      if (perf.At(t, q)) {
        r.SetJointAngles(r.data(), q);
        r.Extend(r.data(), offset, lo, hi);
      }
      if (robot.At(t, q)) {
        r.SetJointAngles(r.data(), q);
        r.Extend(r.data(), Eigen::Vector3d::Zero(), lo, hi);
      }
    }
  }
  lo.z() = std::min(lo.z(), r.floor_z());
  const auto [azimuth, elevation] = CameraAngles(o.camera);
  r.Frame(lo, hi, azimuth, elevation);

  VideoWriter video(o.out, o.width, o.height, fps, o.preset);
  Timing timing;
  mimic::SeriesCursor perf(in.performer), robot(in.robot);
  Eigen::VectorXd q_perf(db.num_joints()), q_robot(db.num_joints());
  q_perf.setZero();
  q_robot.setZero();
  const std::vector<int> mocap = mimic::MocapJoints(db);
  const float performer_rgba[4] = {0.95f, 0.6f, 0.3f, 1.0f};
  char top[256];
  for (int v = 0; v < frames; ++v) {
    if (g_stop) throw RenderError("interrupted; no video written");
    const int64_t t = t0 + static_cast<int64_t>(std::llround(v * 1e9 / fps));
    Stopwatch w;
    perf.At(t, q_perf);
    robot.At(t, q_robot);
    r.SetJointAngles(r.second(), q_perf);
    r.SetJointAngles(r.data(), q_robot);
    r.BeginScene(r.data());
    r.AddRobot(r.second(), offset, performer_rgba);
    double sum2 = 0.0;
    for (int j : mocap) sum2 += (q_robot[j] - q_perf[j]) * (q_robot[j] - q_perf[j]);
    std::snprintf(top, sizeof(top), "t %.2f s\nplant - performer: RMS %.1f deg over %zu mocap joints", 1e-9 * (t - t0),
                  std::sqrt(sum2 / mocap.size()) * 180.0 / M_PI, mocap.size());
    timing.steps.scene += w.Lap();
    unsigned char* frame = video.Acquire();
    timing.steps.wait += w.Lap();
    r.Render(top, "performer (left, mimic/body_pose), DB (right, mimic/plant_state)", frame, timing.steps);
    video.Submit();
  }
  video.Finish();
  PrintSummary(o.out, video.frames(), o.width, o.height, fps, r.gl_name(), o.preset, timing);
  return 0;
}

/// FILE[:FIRST-LAST] into the file and the range (file numbering; -1 when absent).
void ParseTrial(const std::string& arg, Options& o) {
  o.trial = arg;
  const size_t colon = arg.rfind(':');
  if (colon == std::string::npos || colon == arg.size() - 1) return;
  const std::string range = arg.substr(colon + 1);
  int a = 0, b = 0;
  char tail = 0;
  if (std::sscanf(range.c_str(), "%d-%d%c", &a, &b, &tail) != 2 || b < a) {
    throw std::invalid_argument("--trial: expected FILE:FIRST-LAST with FIRST <= LAST, got '" + arg + "'");
  }
  o.trial = arg.substr(0, colon);
  o.first = a;
  o.last = b;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      auto number = [&](double lo) {
        const std::string v = value();
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (end == v.c_str() || *end != '\0' || !std::isfinite(x) || x < lo) {
          throw std::invalid_argument(a + ": expected a number of at least " + std::to_string(static_cast<int>(lo)) + ", got '" + v + "'");
        }
        return x;
      };
      if (a == "-h" || a == "--help") {
        std::cout << kUsage;
        return 0;
      } else if (a == "--model") o.model = value();
      else if (a == "--trial") ParseTrial(value(), o);
      else if (a == "--joints") o.joints = value();
      else if (a == "--recording") o.recording = value();
      else if (a == "--out") o.out = value();
      else if (a == "--width") o.width = static_cast<int>(number(640));
      else if (a == "--height") o.height = static_cast<int>(number(480));
      else if (a == "--fps") o.fps = number(1);
      else if (a == "--duration") {
        o.duration = number(0);
        if (o.duration <= 0) throw std::invalid_argument("--duration: expected a number of seconds above 0");
      }
      else if (a == "--camera") o.camera = value();
      else if (a == "--layout") o.layout = value();
      else if (a == "--residual-scale-mm") o.residual_scale = 1e-3 * number(1);
      else if (a == "--up") o.up = value();
      else if (a == "--shadows") o.shadows = true;
      else if (a == "--backend") {
        const std::string b = value();
        if (b == "auto") o.backend = Backend::kAuto;
        else if (b == "egl") o.backend = Backend::kEgl;
        else if (b == "osmesa") o.backend = Backend::kOsMesa;
        else throw std::invalid_argument("--backend: expected auto, egl or osmesa, got '" + b + "'");
      }
      else if (a == "--preset") {
        o.preset = value();
        static const char* kPresets[] = {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow"};
        if (std::find(std::begin(kPresets), std::end(kPresets), o.preset) == std::end(kPresets)) {
          throw std::invalid_argument("--preset: expected one of x264's presets ultrafast, superfast, veryfast, faster, fast, medium, "
                                      "slow, slower, veryslow, got '" + o.preset + "'");
        }
      }
      else if (a == "--raster-threads") {
        o.raster_threads = static_cast<int>(number(0));
        if (o.raster_threads > 64) throw std::invalid_argument("--raster-threads: at most 64");
      }
      else if (a == "--samples") {
        o.samples = static_cast<int>(number(0));
        if (o.samples > 16) throw std::invalid_argument("--samples: at most 16");
      }
      else throw std::invalid_argument("unknown option '" + a + "'");
    }
    if (o.out.empty()) throw std::invalid_argument("--out is required");
    const bool trial_mode = !o.model.empty() || !o.trial.empty() || !o.joints.empty();
    if (trial_mode == !o.recording.empty()) {
      throw std::invalid_argument("give either --model, --trial and --joints, or --recording");
    }
    if (trial_mode && (o.model.empty() || o.trial.empty() || o.joints.empty())) {
      throw std::invalid_argument("--model, --trial and --joints go together");
    }
    if (trial_mode && o.duration > 0) throw std::invalid_argument("--duration goes with --recording (a trial's frames: --trial FILE:FIRST-LAST)");
    if (o.layout != "overlay" && o.layout != "side") throw std::invalid_argument("--layout: expected overlay or side, got '" + o.layout + "'");
    if (o.width % 2 || o.height % 2) throw std::invalid_argument("--width and --height must be even (H.264 in yuv420p)");
    CameraAngles(o.camera);
  } catch (const std::invalid_argument& e) {
    std::cerr << "mimic-render: " << e.what() << "\n(see mimic-render --help)\n";
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);  // a dead ffmpeg is an error from write(), not a signal
  mju_user_error = OnMujocoError;
  // llvmpipe reads LP_NUM_THREADS when the GL library makes its first context (the probe's too)
  if (o.raster_threads >= 0) ::setenv("LP_NUM_THREADS", std::to_string(o.raster_threads).c_str(), 1);
  else ::setenv("LP_NUM_THREADS", "0", 0);
  try {
    return o.recording.empty() ? RenderTrial(o) : RenderRecording(o);
  } catch (const std::exception& e) {
    std::cerr << "mimic-render: " << e.what() << "\n";
    return 1;
  }
}
