"""Work-order parsing: what is accepted, and that each refusal names its line."""

import os
import tempfile
import unittest

from mes_work_order import WorkOrderError, parse_work_order, read_work_order, request_id


def parse(text, mode="capture", **kwargs):
    kwargs.setdefault("check_files", False)
    return parse_work_order(text, "WO-1", mode, **kwargs)


class RequestIdTest(unittest.TestCase):
    def test_joins_order_serial_part_rivet(self):
        self.assertEqual(request_id("WO-1", "MSN0421", "D5347001-200", "R0012"), "WO-1/MSN0421/D5347001-200/R0012")

    def test_slashes_inside_a_field_cannot_collide(self):
        a = request_id("WO", "A/B", "C", "R1")
        b = request_id("WO", "A", "B/C", "R1")
        self.assertNotEqual(a, b)
        self.assertEqual(a, "WO/A%2FB/C/R1")

    def test_deterministic(self):
        self.assertEqual(request_id("o", "s", "p", "r"), request_id("o", "s", "p", "r"))


class ParseTest(unittest.TestCase):
    def test_minimal_order(self):
        rivets = parse("serial,part,rivet\nMSN1,P-1,R1\nMSN1,P-1,R2\n")
        self.assertEqual([r.rivet for r in rivets], ["R1", "R2"])
        self.assertEqual([r.line for r in rivets], [2, 3])
        self.assertEqual(rivets[0].request_id, "WO-1/MSN1/P-1/R1")
        self.assertIsNone(rivets[0].image_path)
        self.assertIsNone(rivets[0].x_mm)

    def test_header_is_case_insensitive_any_order_and_trimmed(self):
        rivets = parse(" Rivet , SERIAL,part\n R7 , MSN2 , P\n")
        self.assertEqual((rivets[0].serial, rivets[0].part, rivets[0].rivet), ("MSN2", "P", "R7"))

    def test_positions_and_scene(self):
        rivets = parse("serial,part,rivet,x_mm,y_mm,scene\nS,P,R1,12.5,-3,proud_150\nS,P,R2,,,\n")
        self.assertEqual((rivets[0].x_mm, rivets[0].y_mm, rivets[0].scene), (12.5, -3.0, "proud_150"))
        self.assertEqual((rivets[1].x_mm, rivets[1].y_mm, rivets[1].scene), (None, None, ""))

    def test_blank_lines_are_skipped_and_lines_still_counted(self):
        rivets = parse("serial,part,rivet\n\nS,P,R1\n,,\n\nS,P,R2\n\n")
        self.assertEqual([r.line for r in rivets], [3, 6])

    def test_quoted_cell_over_two_lines_keeps_line_numbers(self):
        with self.assertRaisesRegex(WorkOrderError, "^line 4: serial is empty"):
            parse('serial,part,rivet\nS,"P\nQ",R1\n,P,R2\n')

    def test_capture_mode_ignores_the_image_column(self):
        rivets = parse("serial,part,rivet,image\nS,P,R1,missing.png\n", mode="capture", check_files=True)
        self.assertIsNone(rivets[0].image_path)


class RefusalTest(unittest.TestCase):
    def assertRefused(self, text, pattern, mode="capture", **kwargs):
        with self.assertRaisesRegex(WorkOrderError, pattern):
            parse(text, mode=mode, **kwargs)

    def test_empty(self):
        self.assertRefused("", "^line 1: the work order is empty")

    def test_header_only(self):
        self.assertRefused("serial,part,rivet\n\n", "header but no rivets")

    def test_missing_column(self):
        self.assertRefused("serial,rivet\nS,R\n", r"^line 1: missing column\(s\) part")

    def test_unknown_column_lists_the_known_ones(self):
        self.assertRefused("serial,part,rivet,imgae\nS,P,R,x\n", "^line 1: unknown column 'imgae'; the columns are serial")

    def test_duplicate_column(self):
        self.assertRefused("serial,part,rivet,part\nS,P,R,P\n", "^line 1: column 'part' appears twice")

    def test_x_without_y_column(self):
        self.assertRefused("serial,part,rivet,x_mm\nS,P,R,1\n", "^line 1: give both x_mm and y_mm columns")

    def test_field_count(self):
        self.assertRefused("serial,part,rivet\nS,P,R1\nS,P\n", "^line 3: 2 field\\(s\\), the header has 3")

    def test_empty_required_field(self):
        self.assertRefused("serial,part,rivet\nS,P,R1\nS, ,R2\n", "^line 3: part is empty")

    def test_bad_number(self):
        self.assertRefused("serial,part,rivet,x_mm,y_mm\nS,P,R1,1,2\nS,P,R2,1,two\n", "^line 3: y_mm 'two' is not a number")

    def test_non_finite_number(self):
        self.assertRefused("serial,part,rivet,x_mm,y_mm\nS,P,R1,nan,2\n", "^line 2: x_mm 'nan' must be a finite number")

    def test_x_without_y_value(self):
        self.assertRefused("serial,part,rivet,x_mm,y_mm\nS,P,R1,1,\n", "^line 2: give both x_mm and y_mm")

    def test_duplicate_rivet_names_both_lines(self):
        self.assertRefused("serial,part,rivet\nS,P,R1\nS,P,R2\nS,P,R1\n", "^line 4: .* rivet R1 is already on line 2")

    def test_same_rivet_on_another_part_is_fine(self):
        self.assertEqual(len(parse("serial,part,rivet\nS,P1,R1\nS,P2,R1\n")), 2)

    def test_key_too_long(self):
        self.assertRefused("serial,part,rivet\nS,P," + "R" * 130 + "\n", "^line 2: the idempotency key .* at most 128")

    def test_unterminated_quote(self):
        # strict CSV: a quote that never closes is an error, not a silently merged rest of file.
        self.assertRefused('serial,part,rivet\nS,"P,R1\n', "not valid CSV")

    def test_bad_order_id_and_mode(self):
        with self.assertRaisesRegex(WorkOrderError, "--order-id must not be empty"):
            parse_work_order("serial,part,rivet\nS,P,R\n", " ", "capture")
        with self.assertRaisesRegex(WorkOrderError, "--mode 'scan'"):
            parse_work_order("serial,part,rivet\nS,P,R\n", "WO", "scan")

    def test_measure_needs_a_frame_source(self):
        self.assertRefused("serial,part,rivet\nS,P,R1\n", "measure mode needs a frame per rivet", mode="measure")

    def test_measure_empty_image_cell(self):
        self.assertRefused("serial,part,rivet,image\nS,P,R1,a.png\nS,P,R2,\n", "^line 3: image is empty", mode="measure")


class FramesTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.addCleanup(self.dir.cleanup)
        for name in ("R1.png", "R2.png"):
            open(os.path.join(self.dir.name, name), "wb").close()

    def test_relative_image_from_base_dir(self):
        rivets = parse_work_order("serial,part,rivet,image\nS,P,R1,R1.png\n", "WO", "measure", base_dir=self.dir.name)
        self.assertEqual(rivets[0].image_path, os.path.join(self.dir.name, "R1.png"))

    def test_absolute_image_kept(self):
        path = os.path.join(self.dir.name, "R2.png")
        rivets = parse_work_order(f"serial,part,rivet,image\nS,P,R1,{path}\n", "WO", "measure", base_dir="/nowhere")
        self.assertEqual(rivets[0].image_path, path)

    def test_missing_frame_names_line_and_path(self):
        with self.assertRaisesRegex(WorkOrderError, "^line 3: frame '.*R3.png' does not exist"):
            parse_work_order("serial,part,rivet,image\nS,P,R1,R1.png\nS,P,R3,R3.png\n", "WO", "measure",
                             base_dir=self.dir.name)

    def test_image_dir_without_column(self):
        rivets = parse_work_order("serial,part,rivet\nS,P,R1\nS,P,R2\n", "WO", "measure", image_dir=self.dir.name)
        self.assertEqual(rivets[1].image_path, os.path.join(self.dir.name, "R2.png"))

    def test_image_dir_without_column_needs_unique_rivet_ids(self):
        with self.assertRaisesRegex(WorkOrderError, "^line 3: rivet R1 is also on line 2"):
            parse_work_order("serial,part,rivet\nS,P1,R1\nS,P2,R1\n", "WO", "measure", image_dir=self.dir.name)

    def test_read_file_with_byte_order_mark(self):
        path = os.path.join(self.dir.name, "order.csv")
        with open(path, "w", encoding="utf-8-sig") as f:
            f.write("serial,part,rivet,image\r\nS,P,R1,R1.png\r\n")
        rivets = read_work_order(path, "WO", "measure")
        self.assertEqual(rivets[0].image_path, os.path.join(self.dir.name, "R1.png"))

    def test_read_missing_file(self):
        with self.assertRaisesRegex(WorkOrderError, "cannot read work order '.*nope.csv'"):
            read_work_order(os.path.join(self.dir.name, "nope.csv"), "WO", "capture")


if __name__ == "__main__":
    unittest.main()
