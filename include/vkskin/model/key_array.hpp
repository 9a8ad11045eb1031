// SPDX-License-Identifier: MIT
// KeyArray<T>: the key times or values of a Track, shared copy-on-write. A glTF file may point
// 1,200 channels at one sampler; copying the keys per channel cost 2.3 GB on a 2 MB file (SPEC
// section 8 counts an aliased key array once). Copying a KeyArray is O(1) and shares the storage;
// the first mutation of a shared array copies it ("detaches"), so copies never see each other's
// changes. The API is the part of std::vector the project uses.
//
// As with any copy-on-write container, a reference or pointer obtained from a non-const
// operator[] / data() is only valid until the array is next copied or mutated.
#pragma once

#include <algorithm>
#include <cstddef>
#include <initializer_list>
#include <iterator>
#include <memory>
#include <vector>

namespace vkskin {

template <class T>
class KeyArray {
 public:
  using value_type = T;
  using size_type = std::size_t;
  using difference_type = std::ptrdiff_t;
  using reference = T&;
  using const_reference = const T&;
  using pointer = T*;
  using const_pointer = const T*;
  /// Iteration is read-only, so iterating a shared array never copies it.
  using iterator = const T*;
  using const_iterator = const T*;

  KeyArray() = default;
  KeyArray(const std::vector<T>& v) : storage_(v.empty() ? nullptr : std::make_shared<std::vector<T>>(v)) {}
  KeyArray(std::vector<T>&& v) : storage_(v.empty() ? nullptr : std::make_shared<std::vector<T>>(std::move(v))) {}
  KeyArray(std::initializer_list<T> il) : KeyArray(std::vector<T>(il)) {}
  explicit KeyArray(size_type n, const T& value = T()) : KeyArray(std::vector<T>(n, value)) {}
  template <class It, class = typename std::iterator_traits<It>::iterator_category>
  KeyArray(It first, It last) : KeyArray(std::vector<T>(first, last)) {}

  KeyArray& operator=(std::initializer_list<T> il) { return *this = KeyArray(il); }

  /// --- reading: never copies ---
  size_type size() const { return storage_ ? storage_->size() : 0; }
  bool empty() const { return size() == 0; }
  const T* data() const { return storage_ ? storage_->data() : nullptr; }
  const T& operator[](size_type i) const { return (*storage_)[i]; }
  const T& at(size_type i) const { return vector().at(i); }
  const T& front() const { return storage_->front(); }
  const T& back() const { return storage_->back(); }
  const_iterator begin() const { return data(); }
  const_iterator end() const { return data() + size(); }
  const_iterator cbegin() const { return begin(); }
  const_iterator cend() const { return end(); }
  size_type capacity() const { return storage_ ? storage_->capacity() : 0; }

  /// The keys as a std::vector (a view of the shared storage, no copy).
  const std::vector<T>& vector() const { return storage_ ? *storage_ : empty_vector(); }
  operator const std::vector<T>&() const { return vector(); }
  std::vector<T> to_vector() const { return vector(); }

  /// Address of the shared storage (null when empty): equal identities mean the same keys, so an
  /// uploader can store such arrays once.
  const void* identity() const { return storage_.get(); }
  bool shares_storage_with(const KeyArray& other) const { return storage_ && storage_ == other.storage_; }
  long use_count() const { return storage_.use_count(); }

  /// --- writing: detaches a shared array first ---
  T& operator[](size_type i) { return mutable_vector()[i]; }
  T* data() { return empty() ? nullptr : mutable_vector().data(); }
  T& front() { return mutable_vector().front(); }
  T& back() { return mutable_vector().back(); }
  void push_back(const T& v) { mutable_vector().push_back(v); }
  void push_back(T&& v) { mutable_vector().push_back(std::move(v)); }
  template <class... Args>
  T& emplace_back(Args&&... args) { return mutable_vector().emplace_back(std::forward<Args>(args)...); }
  void pop_back() { mutable_vector().pop_back(); }
  void resize(size_type n) { mutable_vector().resize(n); }
  void resize(size_type n, const T& v) { mutable_vector().resize(n, v); }
  void reserve(size_type n) { mutable_vector().reserve(n); }
  void assign(size_type n, const T& v) { *this = KeyArray(std::vector<T>(n, v)); }
  template <class It, class = typename std::iterator_traits<It>::iterator_category>
  void assign(It first, It last) { *this = KeyArray(std::vector<T>(first, last)); }
  void assign(std::initializer_list<T> il) { *this = KeyArray(il); }
  void clear() { storage_.reset(); }
  void swap(KeyArray& other) noexcept { storage_.swap(other.storage_); }
  /// The storage for writing, copied first if another KeyArray shares it.
  std::vector<T>& mutable_vector() {
    if (!storage_) {
      storage_ = std::make_shared<std::vector<T>>();
    } else if (storage_.use_count() > 1) {
      storage_ = std::make_shared<std::vector<T>>(*storage_);
    }
    return *storage_;
  }

  /// `&track.times` still converts to `const std::vector<T>*` (code written when the keys were a
  /// std::vector takes their address that way) as well as to a KeyArray pointer.
  class Address {
   public:
    explicit Address(KeyArray* a) : a_(a) {}
    operator KeyArray*() const { return a_; }
    operator const KeyArray*() const { return a_; }
    operator const std::vector<T>*() const { return &a_->vector(); }
    KeyArray* operator->() const { return a_; }
    KeyArray& operator*() const { return *a_; }

   private:
    KeyArray* a_;
  };
  class ConstAddress {
   public:
    explicit ConstAddress(const KeyArray* a) : a_(a) {}
    operator const KeyArray*() const { return a_; }
    operator const std::vector<T>*() const { return &a_->vector(); }
    const KeyArray* operator->() const { return a_; }
    const KeyArray& operator*() const { return *a_; }

   private:
    const KeyArray* a_;
  };
  Address operator&() { return Address(this); }
  ConstAddress operator&() const { return ConstAddress(this); }

  friend bool operator==(const KeyArray& a, const KeyArray& b) {
    if (a.storage_ == b.storage_) return true;
    return std::equal(a.begin(), a.end(), b.begin(), b.end());
  }
  friend bool operator==(const KeyArray& a, const std::vector<T>& b) {
    return std::equal(a.begin(), a.end(), b.begin(), b.end());
  }

 private:
  static const std::vector<T>& empty_vector() {
    static const std::vector<T> empty;
    return empty;
  }

  std::shared_ptr<std::vector<T>> storage_;  ///< null when empty
};

template <class T>
void swap(KeyArray<T>& a, KeyArray<T>& b) noexcept {
  a.swap(b);
}

}  // namespace vkskin
