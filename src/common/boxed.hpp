// Boxed<T>: an optional value kept on the heap, copied by value, whose type a record may only
// declare. Effects (dynamics/effects.hpp) holds the vehicle elements' parts (the tyre set, the
// speed controller, the drag) this way: dynamics/ declares those types and never includes
// vehicle/, which sits above it, while the records are still copied and compared as values.
//
// It reads like std::optional (has_value, explicit bool, *, ->, emplace, reset, assignment from a
// T). What needs T complete (making, assigning or emplacing one) is a template instantiated where
// T is known; copying and destroying go through two functions recorded then, so a record that
// holds a Boxed<T> of a declared T is copied and destroyed anywhere.
#pragma once

#include <type_traits>
#include <utility>

namespace loopsim {

template <class T>
class Boxed {
 public:
  Boxed() = default;
  Boxed(const Boxed& other) : p_(other.p_ ? other.clone_(other.p_) : nullptr), clone_(other.clone_), delete_(other.delete_) {}
  Boxed(Boxed&& other) noexcept : p_(std::exchange(other.p_, nullptr)), clone_(other.clone_), delete_(other.delete_) {}
  Boxed& operator=(const Boxed& other) {
    if (this != &other) {
      Boxed copy(other);
      swap(copy);
    }
    return *this;
  }
  Boxed& operator=(Boxed&& other) noexcept {
    Boxed moved(std::move(other));
    swap(moved);
    return *this;
  }
  ~Boxed() { reset(); }

  template <class U = T>
    requires(!std::is_same_v<std::remove_cvref_t<U>, Boxed>)
  Boxed& operator=(U&& value) {
    emplace(std::forward<U>(value));
    return *this;
  }
  template <class... Args>
  T& emplace(Args&&... args) {
    T* fresh = new T(std::forward<Args>(args)...);
    reset();
    p_ = fresh;
    clone_ = [](const T* t) { return new T(*t); };
    delete_ = [](T* t) { delete t; };
    return *p_;
  }
  void reset() {
    if (p_) delete_(p_);
    p_ = nullptr;
  }

  bool has_value() const { return p_ != nullptr; }
  explicit operator bool() const { return p_ != nullptr; }
  T& operator*() { return *p_; }
  const T& operator*() const { return *p_; }
  T* operator->() { return p_; }
  const T* operator->() const { return p_; }

 private:
  void swap(Boxed& o) noexcept {
    std::swap(p_, o.p_);
    std::swap(clone_, o.clone_);
    std::swap(delete_, o.delete_);
  }
  T* p_ = nullptr;
  T* (*clone_)(const T*) = nullptr;
  void (*delete_)(T*) = nullptr;
};

}  // namespace loopsim
