#pragma once
// The spool's writer thread: Put (write + fsync + rename + folder fsync) costs milliseconds per
// frame, so the sequencer hands each message over and moves the table on while it is written.
// Nothing is lost on the way: a message counts (its `durable` callback runs) only once Put has
// returned, a full queue blocks the caller (back-pressure, never a drop), Flush() waits for the
// queue to drain, and a failed Put is kept as the writer's error, returned by the next Submit or
// Flush. Messages are written one at a time in submission order, so the spool only ever holds a
// prefix of a session's sequence numbers: after a failure the messages queued behind the failed
// one are dropped unwritten, and ClearError() says where the session's numbering resumes.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "common/status.h"
#include "common/wire.h"
#include "firmware/spool.h"

namespace er {

struct SpoolWriterOptions {
  int max_queued_messages = 3;                 // messages waiting behind the one being written
  std::uint64_t max_queued_bytes = 24ull << 20;  // bytes waiting; a larger single message still
                                                 // goes when the queue is empty
  Status Check() const;
};

class SpoolWriter {
 public:
  // Runs in the writer thread once the message is durable in the spool.
  using Durable = std::function<void()>;
  // Builds a message's wire prefix from its payload, in the writer thread (the payload's CRCs
  // are the costly part of a frame after the write itself).
  using MakePrefix = std::function<std::vector<std::uint8_t>(std::span<const std::uint8_t>)>;

  // `spool` must outlive the writer. The thread starts here and stops in the destructor (which
  // drains the queue first).
  explicit SpoolWriter(Spool& spool, SpoolWriterOptions options = {});
  ~SpoolWriter();
  SpoolWriter(const SpoolWriter&) = delete;
  SpoolWriter& operator=(const SpoolWriter&) = delete;

  // Queues one message for Spool::Put, waiting while the queue is full. When an earlier Put
  // failed, returns that error and queues nothing.
  Status Submit(std::string session_id, std::uint64_t seq, MessageType type,
                std::vector<std::uint8_t> prefix, std::vector<std::uint8_t> payload,
                Durable durable = {});
  // The same with the prefix built by `make_prefix` in the writer thread.
  Status Submit(std::string session_id, std::uint64_t seq, MessageType type,
                MakePrefix make_prefix, std::vector<std::uint8_t> payload, Durable durable = {});
  // Waits until every queued message is written (or dropped after a failure); returns the
  // writer's error, if any.
  Status Flush();
  // Forgets the error so that writing can go on; returns the seq of the message that failed
  // (the session resumes numbering there: nothing after it was written). Only after an error.
  std::uint64_t ClearError();

 private:
  struct Item {
    std::string session_id;
    std::uint64_t seq = 0;
    MessageType type = MessageType::kFrame;
    std::vector<std::uint8_t> prefix, payload;
    MakePrefix make_prefix;  // when set, fills `prefix` in the writer thread
    Durable durable;
    std::uint64_t queued_bytes = 0;  // what Bytes() was when it was queued
    std::uint64_t Bytes() const { return prefix.size() + payload.size(); }
  };
  Status Enqueue(Item item);
  void Loop();

  Spool& spool_;
  SpoolWriterOptions options_;
  std::mutex mu_;
  std::condition_variable cv_;  // queue changes, idle, error, stop
  std::deque<Item> queue_;
  std::uint64_t queued_bytes_ = 0;
  bool busy_ = false;  // the thread is writing an item it took off the queue
  bool stop_ = false;
  Status error_;
  std::uint64_t failed_seq_ = 0;
  std::thread thread_;
};

}  // namespace er
