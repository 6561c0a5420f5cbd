// image_module.cpp - image.h for the program: readImage, writeImage and drawText call into the module
// libprtbake-image.so (image_io.cpp, the only code that uses OpenImageIO), loaded on first use. Only the
// commands that read or write images (light, sky, render, the error plot) load it; a bake never does.
//
// Where it is looked for: beside the running executable (/proc/self/exe), then at the path CMake built it
// to (PRTBAKE_IMAGE_MODULE), so that every executable of the build tree, tests included, finds it.
#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <mutex>

#include "prt/scene/image.h"
#include "prt/scene/paths.h"

namespace prt {

namespace {

struct ImageModule {
  using Read = bool (*)(const std::string&, Image*, std::string*, int, int, int);
  using Encode = bool (*)(const std::string&, const Image&, std::string*, std::string*, bool);
  using Decode = bool (*)(const std::string&, const std::string&, Image*, std::string*);
  using Write = bool (*)(const std::string&, const Image&, std::string*);
  using Text = bool (*)(Image&, int, int, const std::string&, int, const float*);
  Read read = nullptr;
  Decode decode = nullptr;
  Write write = nullptr;
  Encode encode = nullptr;
  Text text = nullptr;
  std::string error;  // why it could not be loaded
};

const ImageModule& imageModule() {
  static ImageModule m;
  static std::once_flag once;
  std::call_once(once, [] {
    const char* name = "libprtbake-image.so";
    std::vector<std::string> candidates;
    char exe[PATH_MAX];
    const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n > 0) {
      std::string dir(exe, size_t(n));
      candidates.push_back(folderOf(dir) + name);
    }
    candidates.push_back(PRTBAKE_IMAGE_MODULE);
    std::string tried;
    for (const std::string& c : candidates) {
      void* h = ::dlopen(c.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!h) {
        const char* e = ::dlerror();
        tried += (tried.empty() ? "" : "; ") + std::string(e ? e : c.c_str());
        continue;
      }
      m.read = reinterpret_cast<ImageModule::Read>(::dlsym(h, "prtbakeReadImage"));
      m.decode = reinterpret_cast<ImageModule::Decode>(::dlsym(h, "prtbakeDecodeImage"));
      m.write = reinterpret_cast<ImageModule::Write>(::dlsym(h, "prtbakeWriteImage"));
      m.text = reinterpret_cast<ImageModule::Text>(::dlsym(h, "prtbakeDrawText"));
      m.encode = reinterpret_cast<ImageModule::Encode>(::dlsym(h, "prtbakeEncodeExr"));
      if (m.read && m.decode && m.write && m.text && m.encode) return;  // kept loaded for the life of the process
      m = ImageModule();
      tried += (tried.empty() ? "" : "; ") + c + ": not the prtbake image module";
      ::dlclose(h);
    }
    m.error = "images need the module " + std::string(name) + ", which cannot be loaded (" + tried + ")";
  });
  return m;
}

}  // namespace

bool readImage(const std::string& path, Image* out, std::string* error, int maxChannels, int expectWidth, int expectHeight) {
  const ImageModule& m = imageModule();
  if (!m.read) {
    *out = Image();
    *error = path + ": " + m.error;
    return false;
  }
  return m.read(path, out, error, maxChannels, expectWidth, expectHeight);
}

bool encodeExr(const std::string& name, const Image& img, std::string* bytes, std::string* error, bool half) {
  const ImageModule& m = imageModule();
  if (!m.encode) {
    *error = name + ": " + m.error;
    return false;
  }
  return m.encode(name, img, bytes, error, half);
}

bool decodeImage(const std::string& name, const std::string& bytes, Image* out, std::string* error) {
  const ImageModule& m = imageModule();
  if (!m.decode) {
    *out = Image();
    *error = name + ": " + m.error;
    return false;
  }
  return m.decode(name, bytes, out, error);
}

bool writeImage(const std::string& path, const Image& img, std::string* error) {
  const ImageModule& m = imageModule();
  if (!m.write) {
    *error = path + ": " + m.error;
    return false;
  }
  return m.write(path, img, error);
}

bool drawText(Image& img, int x, int y, const std::string& text, int size, const float rgb[3]) {
  const ImageModule& m = imageModule();
  return m.text && m.text(img, x, y, text, size, rgb);
}

}  // namespace prt
