#pragma once

#include <filesystem>
#include <string>

namespace obscura::testing {

// A self-signed certificate for `host` (an IP address or DNS name), with its private
// key, written as PEM files into `dir`: certificate.pem and key.pem. Made with the
// OpenSSL API, valid for an hour, so TLS tests need nothing from outside.
struct TlsFiles {
  std::filesystem::path certificate, key;
};
TlsFiles make_self_signed_certificate(const std::filesystem::path& dir, const std::string& host);

}  // namespace obscura::testing
