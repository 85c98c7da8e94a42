"""tcpcal-server from another language: Python stubs generated at build time
from the project's .proto files (protoc + Debian's grpc_python_plugin), run
with Debian's python3-grpcio and python3-protobuf. Proves the .proto files
are a usable API on their own.

usage: python_client_test.py --stubs DIR --server BINARY --datasets DIR
"""

import argparse
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import unittest

ARGS = None


def load_stubs(folder):
    sys.path.insert(0, folder)
    global grpc, calibration_pb2, tool_library_pb2, service_pb2
    global service_pb2_grpc, health_pb2, health_pb2_grpc
    global reflection_pb2, reflection_pb2_grpc, descriptor_pb2
    import grpc
    from google.protobuf import descriptor_pb2
    from tcpcal.v1 import calibration_pb2, tool_library_pb2
    from tcpcal.v1 import service_pb2, service_pb2_grpc
    # Standard protocols, kept under standard/ so they do not shadow the
    # grpc package.
    from standard import health_pb2, health_pb2_grpc
    from standard import reflection_pb2, reflection_pb2_grpc


def read_problems(path):
    """The CSV of FORMAT.md with quaternion columns, one problem per
    (robot, tool), as a cell program would build its requests."""
    problems = {}
    with open(path, newline="") as f:
        rows = (line for line in f if not line.startswith("#"))
        for row in csv.DictReader(rows):
            key = (row["robot"], row["tool"])
            if key not in problems:
                problems[key] = calibration_pb2.Problem(
                    robot=row["robot"], tool=row["tool"],
                    source=os.path.basename(path))
            pose = problems[key].poses.add()
            pose.position.x, pose.position.y, pose.position.z = (
                float(row["x"]), float(row["y"]), float(row["z"]))
            pose.quaternion.w = float(row["qw"])
            pose.quaternion.x = float(row["qx"])
            pose.quaternion.y = float(row["qy"])
            pose.quaternion.z = float(row["qz"])
            pose.group = int(row.get("group") or 0)
    return list(problems.values())


class PythonClientTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="tcpcal_python_test_")
        cls.log = open(os.path.join(cls.dir, "server.log"), "w")
        cls.server = subprocess.Popen(
            [ARGS.server, "--listen=127.0.0.1:0",
             "--db=" + os.path.join(cls.dir, "tools.db")],
            stdout=subprocess.PIPE, stderr=cls.log, text=True)
        line = cls.server.stdout.readline()
        if "listening on " not in line:
            raise RuntimeError("tcpcal-server did not start: " + line)
        cls.address = line.strip().split("listening on ")[1]
        cls.channel = grpc.insecure_channel(cls.address)
        grpc.channel_ready_future(cls.channel).result(timeout=30)
        cls.stub = service_pb2_grpc.CalibrationServiceStub(cls.channel)

    @classmethod
    def tearDownClass(cls):
        cls.channel.close()
        cls.server.send_signal(signal.SIGTERM)
        code = cls.server.wait(timeout=30)
        cls.log.close()
        shutil.rmtree(cls.dir)
        if code != 0:
            raise RuntimeError("tcpcal-server exited with %d" % code)

    def test_calibrate_a_dataset_and_read_the_tool_library(self):
        path = os.path.join(ARGS.datasets, "four_point.csv")
        with open(os.path.join(ARGS.datasets, "four_point.truth.json")) as f:
            truth = json.load(f)["problems"][0]
        problem = read_problems(path)[0]
        request = service_pb2.CalibrateRequest(
            problem=problem, request_id="py-1",
            save=tool_library_pb2.SaveRequest(save=True, note="from python"))
        response = self.stub.Calibrate(request, timeout=30)
        result = response.result
        self.assertEqual(result.status, calibration_pb2.STATUS_OK,
                         result.message)
        self.assertEqual(response.request_id, "py-1")
        # The estimate is within the chi-square bound (3 dof, p = 0.001) of
        # the truth under the Cramer-Rao covariance.
        error = [result.tcp.x - truth["tcp"][0], result.tcp.y - truth["tcp"][1],
                 result.tcp.z - truth["tcp"][2]]
        chi2 = mahalanobis2(error, truth["crlb_tcp_cov"])
        self.assertLess(chi2, 16.27, (error, chi2))
        self.assertTrue(response.save.saved, response.save.reason)
        self.assertEqual(response.save.record.revision, 1)

        current = self.stub.GetTool(
            tool_library_pb2.GetToolRequest(robot=problem.robot,
                                            tool=problem.tool), timeout=30)
        self.assertEqual(current.tcp, result.tcp)
        self.assertEqual(current.note, "from python")
        listed = self.stub.ListTools(
            tool_library_pb2.ListToolsRequest(robot=problem.robot), timeout=30)
        self.assertEqual([t.tool for t in listed.tools], [problem.tool])
        history = self.stub.ToolHistory(
            tool_library_pb2.ToolHistoryRequest(robot=problem.robot,
                                                tool=problem.tool), timeout=30)
        self.assertEqual([r.revision for r in history.records], [1])

    def test_unknown_tool_is_not_found(self):
        with self.assertRaises(grpc.RpcError) as caught:
            self.stub.GetTool(tool_library_pb2.GetToolRequest(
                robot="nobody", tool="nothing"), timeout=30)
        self.assertEqual(caught.exception.code(), grpc.StatusCode.NOT_FOUND)
        self.assertIn("nothing", caught.exception.details())

    def test_an_empty_request_is_invalid_argument(self):
        with self.assertRaises(grpc.RpcError) as caught:
            self.stub.Calibrate(service_pb2.CalibrateRequest(), timeout=30)
        self.assertEqual(caught.exception.code(),
                         grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("poses", caught.exception.details())

    def test_bytes_that_do_not_parse_are_invalid_argument(self):
        raw = self.channel.unary_unary(
            "/tcpcal.v1.CalibrationService/Calibrate",
            request_serializer=lambda b: b, response_deserializer=lambda b: b)
        with self.assertRaises(grpc.RpcError) as caught:
            raw(b"\xff\xff\xff\xff\x0f\x12", timeout=30)
        self.assertEqual(caught.exception.code(),
                         grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("do not parse", caught.exception.details())

    def test_a_stream_message_that_does_not_parse_ends_the_stream_clearly(self):
        problem = read_problems(os.path.join(ARGS.datasets, "four_point.csv"))[0]
        good = service_pb2.BatchRequestChunk(requests=[
            service_pb2.CalibrateRequest(problem=problem)]).SerializeToString()
        raw = self.channel.stream_stream(
            "/tcpcal.v1.CalibrationService/CalibrateBatch",
            request_serializer=lambda b: b, response_deserializer=lambda b: b)
        answered = []
        with self.assertRaises(grpc.RpcError) as caught:
            for message in raw(iter([good, b"\xff\xff\xff\xff\x0f\x12"]),
                               timeout=30):
                answered += service_pb2.BatchResponseChunk.FromString(
                    message).items
        self.assertEqual(caught.exception.code(),
                         grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("message 2 of the stream", caught.exception.details())
        # The good part before it is answered.
        self.assertEqual([item.index for item in answered], [0])

    def test_calibrate_batch_streams_every_result(self):
        problems = read_problems(os.path.join(ARGS.datasets, "fleet.csv"))
        chunks = [service_pb2.BatchRequestChunk(requests=[
            service_pb2.CalibrateRequest(problem=p) for p in problems[i:i + 7]])
            for i in range(0, len(problems), 7)]
        seen = {}
        for chunk in self.stub.CalibrateBatch(iter(chunks), timeout=60):
            for item in chunk.items:
                seen[item.index] = item.response.result
        self.assertEqual(sorted(seen), list(range(len(problems))))
        for index, result in seen.items():
            self.assertEqual(result.tool, problems[index].tool)
            self.assertEqual(result.status, calibration_pb2.STATUS_OK)

    def test_health_answers_serving(self):
        health = health_pb2_grpc.HealthStub(self.channel)
        response = health.Check(health_pb2.HealthCheckRequest(), timeout=30)
        self.assertEqual(response.status,
                         health_pb2.HealthCheckResponse.SERVING)

    def test_reflection_lists_and_describes_the_services(self):
        reflection = reflection_pb2_grpc.ServerReflectionStub(self.channel)
        requests = [
            reflection_pb2.ServerReflectionRequest(list_services=""),
            reflection_pb2.ServerReflectionRequest(
                file_containing_symbol="tcpcal.v1.CalibrationService"),
        ]
        responses = list(reflection.ServerReflectionInfo(iter(requests),
                                                         timeout=30))
        self.assertEqual(len(responses), 2)
        names = {s.name for s in
                 responses[0].list_services_response.service}
        self.assertIn("tcpcal.v1.CalibrationService", names)
        self.assertIn("grpc.health.v1.Health", names)
        files = [descriptor_pb2.FileDescriptorProto.FromString(raw) for raw in
                 responses[1].file_descriptor_response.file_descriptor_proto]
        services = {s.name for f in files for s in f.service}
        self.assertIn("CalibrationService", services)


def mahalanobis2(e, cov):
    """e^T C^-1 e for a row-major 3x3 C (Cramer's rule, no numpy needed)."""
    a, b, c, d, e_, f, g, h, i = cov
    det = a * (e_ * i - f * h) - b * (d * i - f * g) + c * (d * h - e_ * g)
    inv = [(e_ * i - f * h), -(b * i - c * h), (b * f - c * e_),
           -(d * i - f * g), (a * i - c * g), -(a * f - c * d),
           (d * h - e_ * g), -(a * h - b * g), (a * e_ - b * d)]
    inv = [v / det for v in inv]
    return sum(e[r] * inv[3 * r + k] * e[k] for r in range(3)
               for k in range(3))


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--stubs", required=True)
    parser.add_argument("--server", required=True)
    parser.add_argument("--datasets", required=True)
    ARGS, rest = parser.parse_known_args()
    load_stubs(ARGS.stubs)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
