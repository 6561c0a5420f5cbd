// input_error.h - the one internal error type for untrusted input. A reader (the glTF loader, the baked glTF
// writer, the manifest and light readers) throws it deep inside, naming the object and the problem, and its
// entry point catches it and returns false with a message that names the file: nothing throws out of
// prtbake's functions. Checks of prtbake's own invariants are asserts (on in the sanitizer build), not this.
#pragma once

#include <string>

namespace prt {

struct InputError {
  std::string message;
};

[[noreturn]] inline void throwInputError(const std::string& message) { throw InputError{message}; }
// "OBJECT: PROBLEM" (just the problem when object is empty), e.g. ("accessors[3]", "count is 0").
[[noreturn]] inline void throwInputError(const std::string& object, const std::string& problem) {
  throw InputError{object.empty() ? problem : object + ": " + problem};
}

}  // namespace prt
