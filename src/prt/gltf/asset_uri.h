// asset_uri.h - the files a glTF may make prtbake read: percent-decoding and the asset root rule.
//
// A glTF names other files by URI (buffers[].uri, images[].uri; the extensions prtbake reads refer to
// images only through images[]). An asset from someone else must not make prtbake read a file outside its
// folder: the baked glTF copies every buffer and image it reads into its output (a buffer needs only the
// right byteLength, an image only PNG magic bytes), and CI publishes that output. The rule, for every
// subcommand that reads a glTF (bake, render, error, merge --input):
//
//  * a data: URI is decoded as it is (it holds its own bytes);
//  * any other URI with a scheme (RFC 3986, 3.1: ALPHA *(ALPHA / DIGIT / "+" / "-" / ".") ":" before the
//    first '/', '?' or '#': file:, http:, a Windows drive letter) is refused;
//  * a relative reference is percent-decoded (RFC 3986, 2.1: "%XX" is the byte XX; '+' and everything else
//    are themselves; a '%' not followed by two hex digits, or an escaped NUL, is refused), and an absolute
//    path (the decoded name starts with '/') is refused;
//  * the decoded name is joined to the folder of the glTF file, and its real path (every symbolic link
//    followed, "." and ".." resolved; realpath(3) semantics, applied to the part that exists) must lie
//    inside the asset root: the real path of the glTF file's folder, or the folder given with
//    --asset-root DIR (LoadOptions::assetRoot), which must hold the glTF file (for a library whose assets
//    share a texture folder above them).
//
// Every reader of a glTF's files goes through assetFile() and reads the real path it returns: the loader's
// pre-pass (which checks buffers and images), tinygltf (whose file callbacks read only the buffer files the
// pre-pass accepted), and the image reader (LoadedDocument::uriImageBytes, document.h: the textures the loader
// decodes, the images the baked glTF writer embeds, which also embeds the buffers' bytes the loader read).
#pragma once

#include <string>

namespace prt {

// RFC 3986 percent-decoding of a URI reference (see above; '+' stays '+', unlike the HTML-form rule).
std::string percentDecode(const std::string& uri);

// True if `uri` has a '%' not followed by two hex digits, or an escaped NUL ("%00"), which no file name holds.
bool badPercentEscape(const std::string& uri);

// The real path of the asset root for a glTF file in folder baseDir: root, or baseDir when root is empty.
// Returns false with *problem when root is not an existing directory or does not hold baseDir.
bool assetRoot(const std::string& baseDir, const std::string& root, std::string* realRoot, std::string* problem);

// The file that `uri` (not a data: URI) of a glTF file in folder baseDir stands for: *path gets its real
// path (which need not exist). Returns false with *problem ("its uri \"U\" ...", naming the rule) when the
// rule refuses it. realRoot: from assetRoot().
bool assetFile(const std::string& uri, const std::string& baseDir, const std::string& realRoot, std::string* path, std::string* problem);

// True if path (a real path) is realRoot or lies inside it, compared by whole path components.
bool insideRoot(const std::string& path, const std::string& realRoot);

}  // namespace prt
