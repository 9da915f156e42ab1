#include "preview/camera.h"

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

namespace probe::preview {

glm::vec3 OrbitCamera::eye() const {
  const float yaw = glm::radians(yawDegrees);
  const float pitch = glm::radians(std::clamp(pitchDegrees, -89.0f, 89.0f));
  return distance * glm::vec3(std::cos(pitch) * std::sin(yaw), std::sin(pitch),
                              std::cos(pitch) * std::cos(yaw));
}

glm::mat4 OrbitCamera::view() const {
  return glm::lookAt(eye(), glm::vec3(0.0f), glm::vec3(0.0f, 1.0f, 0.0f));
}

glm::mat4 OrbitCamera::projection(float aspect) const {
  return glm::perspective(glm::radians(fovYDegrees), aspect, nearPlane, farPlane);
}

glm::vec3 OrbitCamera::rayDirection(float px, float py, int width, int height) const {
  const float aspect = static_cast<float>(width) / static_cast<float>(height);
  const float tanHalf = std::tan(glm::radians(fovYDegrees) * 0.5f);
  const float ndcX = 2.0f * px / static_cast<float>(width) - 1.0f;
  const float ndcY = 1.0f - 2.0f * py / static_cast<float>(height);
  const glm::vec3 forward = glm::normalize(-eye());
  const glm::vec3 right = glm::normalize(glm::cross(forward, glm::vec3(0.0f, 1.0f, 0.0f)));
  const glm::vec3 up = glm::cross(right, forward);
  return glm::normalize(forward + ndcX * aspect * tanHalf * right + ndcY * tanHalf * up);
}

glm::vec3 OrbitCamera::right() const {
  const glm::mat4 v = view();
  return {v[0][0], v[1][0], v[2][0]};
}

}  // namespace probe::preview
