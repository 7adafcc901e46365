#include "trinocular_nbv/core/map_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace trinocular_nbv
{
namespace
{
void setError(std::string* error, const std::string& text)
{
  if (error)
    *error = text;
}
}  // namespace

bool isSafeMapBasename(const std::string& basename)
{
  if (basename.empty() || basename.back() == '/' || basename.find("..") != std::string::npos)
    return false;
  for (const char c : basename)
  {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '.' || c == '/' || c == '-';
    if (!ok)
      return false;
  }
  return true;
}

bool writeFileAtomically(const std::string& path, const std::string& contents, std::string* error)
{
  std::string tmpl = path + ".tmpXXXXXX";
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0)
  {
    setError(error, "cannot create a temporary file for " + path + ": " + std::strerror(errno));
    return false;
  }
  const std::string tmp_path(name.data());
  const auto fail = [&](const std::string& what) {
    setError(error, what + " " + tmp_path + ": " + std::strerror(errno));
    ::close(fd);
    ::unlink(tmp_path.c_str());
    return false;
  };
  std::size_t written = 0;
  while (written < contents.size())
  {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0)
      return fail("cannot write");
    written += static_cast<std::size_t>(n);
  }
  // mkstemp creates 0600; a map is an ordinary file.
  if (::fchmod(fd, 0644) != 0 || ::fsync(fd) != 0)
    return fail("cannot flush");
  if (::close(fd) != 0)
  {
    setError(error, "cannot close " + tmp_path + ": " + std::strerror(errno));
    ::unlink(tmp_path.c_str());
    return false;
  }
  if (::rename(tmp_path.c_str(), path.c_str()) != 0)
  {
    setError(error, "cannot rename " + tmp_path + " to " + path + ": " + std::strerror(errno));
    ::unlink(tmp_path.c_str());
    return false;
  }
  return true;
}

}  // namespace trinocular_nbv
