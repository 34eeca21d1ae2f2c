"""A counting TCP proxy on 127.0.0.1 for scripts/check-llm-server.sh: forwards every connection
to the llama-cpp-python server and writes one line to the log for each chat-completions request
line it sees, when it sees it (the server's own access log writes a line only when a reply is
finished, so it cannot count a request that was abandoned or cut). When the server closes or
dies, the client's connection is closed too, as a direct connection would be.

Usage: llm-count-proxy.py LISTEN_PORT UPSTREAM_PORT LOG
"""

import socket
import sys
import threading

MARK = b"POST /v1/chat/completions "


def pump(src, dst, log, lock, count):
    tail = b""
    try:
        while True:
            data = src.recv(65536)
            if not data:
                break
            if log is not None:
                seen = tail + data
                n = seen.count(MARK)
                if n:
                    with lock:
                        for _ in range(n):
                            count[0] += 1
                            log.write(f"request {count[0]}\n")
                        log.flush()
                tail = seen[-(len(MARK) - 1):] if MARK not in seen[-len(MARK):] else b""
            dst.sendall(data)
    except OSError:
        pass
    finally:
        for s in (src, dst):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass


def main():
    listen_port, upstream_port, log_path = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    log = open(log_path, "a", encoding="utf-8")
    lock = threading.Lock()
    count = [0]
    server = socket.socket()
    server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    server.bind(("127.0.0.1", listen_port))
    server.listen(16)
    while True:
        client, _ = server.accept()
        try:
            upstream = socket.create_connection(("127.0.0.1", upstream_port))
        except OSError:
            client.close()
            continue
        threading.Thread(target=pump, args=(client, upstream, log, lock, count), daemon=True).start()
        threading.Thread(target=pump, args=(upstream, client, None, lock, count), daemon=True).start()


if __name__ == "__main__":
    main()
