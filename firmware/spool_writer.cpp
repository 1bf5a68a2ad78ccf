#include "firmware/spool_writer.h"

#include "common/log.h"

namespace er {

Status SpoolWriterOptions::Check() const {
  if (max_queued_messages < 1)
    return {Code::kInvalidArgument, "spool writer: max_queued_messages: expected >= 1"};
  return Status::Ok();
}

SpoolWriter::SpoolWriter(Spool& spool, SpoolWriterOptions options)
    : spool_(spool), options_(options) {
  if (options_.max_queued_messages < 1) options_.max_queued_messages = 1;
  thread_ = std::thread([this] { Loop(); });
}

SpoolWriter::~SpoolWriter() {
  {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return queue_.empty() && !busy_; });
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

Status SpoolWriter::Submit(std::string session_id, std::uint64_t seq, MessageType type,
                           std::vector<std::uint8_t> prefix, std::vector<std::uint8_t> payload,
                           Durable durable) {
  return Enqueue(Item{std::move(session_id), seq, type, std::move(prefix), std::move(payload),
                      {}, std::move(durable)});
}

Status SpoolWriter::Submit(std::string session_id, std::uint64_t seq, MessageType type,
                           MakePrefix make_prefix, std::vector<std::uint8_t> payload,
                           Durable durable) {
  return Enqueue(Item{std::move(session_id), seq, type, {}, std::move(payload),
                      std::move(make_prefix), std::move(durable)});
}

Status SpoolWriter::Enqueue(Item item) {
  const std::uint64_t bytes = item.Bytes();
  {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] {
      if (!error_.ok() || queue_.empty()) return true;
      return static_cast<int>(queue_.size()) < options_.max_queued_messages &&
             queued_bytes_ + bytes <= options_.max_queued_bytes;
    });
    if (!error_.ok()) return error_;
    queued_bytes_ += bytes;
    item.queued_bytes = bytes;
    queue_.push_back(std::move(item));
  }
  cv_.notify_all();
  return Status::Ok();
}

Status SpoolWriter::Flush() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return queue_.empty() && !busy_; });
  return error_;
}

std::uint64_t SpoolWriter::ClearError() {
  std::lock_guard<std::mutex> lock(mu_);
  error_ = Status::Ok();
  return failed_seq_;
}

void SpoolWriter::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stop_, and nothing left
    Item item = std::move(queue_.front());
    queue_.pop_front();
    queued_bytes_ -= item.queued_bytes;
    busy_ = true;
    lock.unlock();
    cv_.notify_all();  // room in the queue
    if (item.make_prefix) {
      item.prefix = item.make_prefix(item.payload);
      item.make_prefix = nullptr;
    }
    const Status s = spool_.Put(item.session_id, item.seq, item.type, item.prefix, item.payload);
    if (s.ok() && item.durable) item.durable();
    const std::string session_id = std::move(item.session_id);
    const std::uint64_t seq = item.seq;
    item = Item{};  // frees the frame before the next wait
    lock.lock();
    busy_ = false;
    if (!s.ok()) {
      Log("spool")->error("{}/{} not written: {}; {} queued message(s) behind it dropped",
                          session_id, Spool::FileName(seq), s.ToString(), queue_.size());
      error_ = s;
      failed_seq_ = seq;
      queue_.clear();
      queued_bytes_ = 0;
    }
    cv_.notify_all();
  }
}

}  // namespace er
