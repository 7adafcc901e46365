#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

namespace trinocular_nbv
{
namespace fuzz
{

/// Reads typed values off the front of a fuzzer's input; past its end every value is zero and every byte
/// string empty, so each input maps to one message whatever its length.
class FuzzInput
{
public:
  FuzzInput(const uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  template <typename T>
  T take()
  {
    static_assert(std::is_trivially_copyable<T>::value, "plain values only");
    T value{};
    const std::size_t n = std::min(sizeof(T), size_);
    if (n > 0)  // an empty input may come as a null pointer
      std::memcpy(&value, data_, n);
    data_ += n;
    size_ -= n;
    return value;
  }

  /// One of the values; the choice is the next byte modulo their count.
  template <typename T, std::size_t N>
  const T& pick(const T (&values)[N])
  {
    return values[take<uint8_t>() % N];
  }

  /// Up to max_bytes bytes: as many as the next 32-bit value says, at most what is left.
  std::vector<uint8_t> bytes(std::size_t max_bytes)
  {
    const std::size_t n = std::min<std::size_t>({ static_cast<std::size_t>(take<uint32_t>()), max_bytes, size_ });
    std::vector<uint8_t> out(data_, data_ + n);
    data_ += n;
    size_ -= n;
    return out;
  }

  std::vector<uint8_t> rest() { return bytes(size_); }
  std::size_t remaining() const { return size_; }

private:
  const uint8_t* data_;
  std::size_t size_;
};

/// A property the code under test promised and broke: abort, which libFuzzer and the replay test report.
inline void require(bool holds)
{
  if (!holds)
    std::abort();
}

}  // namespace fuzz
}  // namespace trinocular_nbv
